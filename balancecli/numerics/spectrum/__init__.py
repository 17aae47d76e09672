"""The characteristic equation and its roots: one joint, m joints, crossings, scans, D-curves."""
