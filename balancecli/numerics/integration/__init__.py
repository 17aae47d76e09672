"""Time stepping of the full delayed equations: one joint, m joints, the RK4 tableau."""
