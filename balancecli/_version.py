"""The version of balance (a module of its own, so that any module may read it without
importing the package and its API)."""

__version__ = "0.6.0"
