"""The models and controllers: the contracts, each model, the conformance suite."""
