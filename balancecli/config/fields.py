"""Deprecated: the 0.6.0 path of the field vocabulary (now :mod:`.common`) and of the
chart's spec (now :mod:`.chart`). It re-exports every name of both, private ones
included, with a DeprecationWarning; it goes in the next release (CHANGELOG.md). Nothing
in the package imports it (tests/project/test_layering.py)."""

from . import _reexport

globals().update(_reexport(__name__))
