"""The compiled (numba) rightmost-root engines and the dispatch to them or to numpy."""
