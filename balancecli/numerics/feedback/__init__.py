"""The delayed PDA feedback law and the saturating actuator, written once."""
