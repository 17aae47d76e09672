"""Deprecated: the 0.6.0 path of the specs of tau-crit, hopf, simulate and basin (now
:mod:`.tau_crit`, :mod:`.hopf`, :mod:`.simulate`, :mod:`.basin`, what they share
:mod:`.system`, the field vocabulary :mod:`.common`). It re-exports every name of those
modules, private ones included, with a DeprecationWarning; it goes in the next release
(CHANGELOG.md). Nothing in the package imports it (tests/project/test_layering.py)."""

from . import _reexport

globals().update(_reexport(__name__))
