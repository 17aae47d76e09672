"""The numerics of the family: pure functions on arrays, in sub-packages by role.

``spectrum``
    the characteristic quasi-polynomial and its roots, one joint (:mod:`.spectrum.roots`)
    and m joints (:mod:`.spectrum.matrix_roots`); the Chebyshev generator, crossings and
    switches, scans in the delay, D-curves, stabilisability.
``engines``
    the compiled (numba) rightmost-root engines and their dispatch (:mod:`.engines.kernels`).
``integration``
    the time stepping of the full equations: one joint, m joints, the RK4 tableau.
``feedback``
    the delayed PDA law and the saturating actuator, written once.
``bifurcation``
    the Hopf normal form and the continuation of periodic orbits.

and, beside them, the status flags (:mod:`.flags`), the engines' tolerances
(:mod:`.tolerances`) and the one dispatch point per analysis (:mod:`.analyses`). No module
imports in a circle (tests/project/test_layering.py).

The flat module paths of 0.6.0 (``balancecli.numerics.roots`` ...) still import, as the
same module objects, with a DeprecationWarning naming the new path; they go in the next
release (CHANGELOG.md).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

MOVED = {
    **{m: "spectrum" for m in ("roots", "matrix_roots", "generator", "crossings", "scans",
                               "dcurves", "stabilisability")},
    **{m: "engines" for m in ("kernels", "rightmost_kernel", "matrix_kernel")},
    **{m: "integration" for m in ("integrate", "integrate_joints", "tableau")},
    **{m: "feedback" for m in ("control", "actuator")},
    **{m: "bifurcation" for m in ("normal_form", "orbits")},
}
"""The 0.6.0 modules and the sub-package each now lives in."""


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``balancecli.numerics.<old>`` as the module at its new path."""

    def find_spec(self, fullname, path=None, target=None):
        head, _, old = fullname.rpartition(".")
        if head != __name__ or old not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        old = spec.name.rpartition(".")[2]
        new = f"{__name__}.{MOVED[old]}.{old}"
        warnings.warn(f"{spec.name} moved to {new}; the old path goes in the next release",
                      DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module):
        """The module at the new path is executed already."""


if not any(isinstance(f, _Alias) for f in sys.meta_path):
    sys.meta_path.append(_Alias())
