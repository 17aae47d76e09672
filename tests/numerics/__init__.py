"""The numerics: roots, engines, integrators, orbits, the normal form, the rules written once."""
