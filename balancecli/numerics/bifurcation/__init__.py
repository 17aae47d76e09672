"""The Hopf normal form and the continuation of periodic orbits from it."""
