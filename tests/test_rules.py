"""The rules written once -- the status flags (numerics/flags.py) and the RK4 tableau
(numerics/tableau.py) -- against the values they always had and against exact results."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from balancecli.jobs import basin
from balancecli.numerics import (
    crossings,
    flags,
    integrate,
    integrate_joints,
    kernels,
    orbits,
    roots,
)
from balancecli.numerics.flags import (
    BasinStatus,
    BranchStatus,
    CrossingStatus,
    SimulationStatus,
    SpectrumStatus,
    Stability,
)
from balancecli.numerics.tableau import DENOMINATOR, NODES, WEIGHTS

WRITTEN = {
    SpectrumStatus: "ok boundary methods_disagree neutral_degenerate neutral_unstable",
    CrossingStatus: "ok no_crossing unstable_at_zero_delay degenerate",
    SimulationStatus: "ok fell nonfinite",
    BranchStatus: "complete not_converged returned_to_zero no_hopf_point period_unbounded",
    BasinStatus: "ok linearly_unstable no_fall_in_range falls_below_range non_monotone "
                 "undefined bounded_sway",
    Stability: "unstable stable",
}
"""The flag_meanings the HDF5 files of 0.6.0 carry (then written by hand in each module)."""


@pytest.mark.parametrize("family", flags.FAMILIES, ids=lambda f: f.__name__)
def test_the_flag_attributes_are_the_ones_the_files_always_had(family):
    attrs = flags.cf_attributes(family)
    assert attrs["flag_meanings"] == WRITTEN[family]
    values = attrs["flag_values"]
    assert values.dtype == np.int8
    assert values.tobytes() == np.arange(len(family), dtype=np.int8).tobytes()


def test_every_family_is_written_down():
    assert set(flags.FAMILIES) == set(WRITTEN)


def test_the_old_names_are_the_flags():
    S, C, R, B, P = SpectrumStatus, CrossingStatus, SimulationStatus, BranchStatus, BasinStatus
    assert (roots.OK, roots.BOUNDARY, roots.DISAGREE, roots.NEUTRAL_DEGENERATE,
            roots.NEUTRAL_UNSTABLE) == tuple(S)
    assert (crossings.OK, crossings.NO_CROSSING, crossings.UNSTABLE_AT_ZERO_DELAY,
            crossings.DEGENERATE) == tuple(C)
    assert (integrate.OK, integrate.FELL, integrate.NONFINITE) == tuple(R)
    assert (integrate_joints.OK, integrate_joints.FELL, integrate_joints.NONFINITE) == tuple(R)
    assert (kernels.FELL, kernels.NONFINITE) == (R.FELL, R.NONFINITE)
    assert (orbits.COMPLETE, orbits.NOT_CONVERGED, orbits.RETURNED, orbits.NO_HOPF,
            orbits.LONG_PERIOD) == tuple(B)
    assert (basin.OK, basin.UNSTABLE, basin.NO_FALL, basin.BELOW_RANGE, basin.NON_MONOTONE,
            basin.UNDEFINED, basin.SWAY) == tuple(P)
    for module, family in ((roots, S), (crossings, C), (integrate, R), (orbits, B),
                           (basin, P)):
        assert module.FLAG_MEANINGS == WRITTEN[family], module
    assert set(orbits.STATUS_TEXT) == set(B)


def test_the_tableau_has_order_four():
    """The classical RK4 conditions, exactly: sum b = 1, sum b c = 1/2, sum b c^2 = 1/3,
    sum b a c = 1/6 and the four of order four, with a_(i,i-1) = c_i the only a_ij."""
    c = [Fraction(x) for x in NODES]
    b = [Fraction(w) / Fraction(DENOMINATOR) for w in WEIGHTS]
    a = [[c[i] if j == i - 1 else Fraction(0) for j in range(4)] for i in range(4)]
    ac = [sum(a[i][j] * c[j] for j in range(4)) for i in range(4)]
    assert [sum(a[i]) for i in range(4)] == c
    assert sum(b) == 1
    assert sum(bi * ci for bi, ci in zip(b, c)) == Fraction(1, 2)
    assert sum(bi * ci**2 for bi, ci in zip(b, c)) == Fraction(1, 3)
    assert sum(b[i] * ac[i] for i in range(4)) == Fraction(1, 6)
    assert sum(bi * ci**3 for bi, ci in zip(b, c)) == Fraction(1, 4)
    assert sum(b[i] * c[i] * ac[i] for i in range(4)) == Fraction(1, 8)
    assert sum(b[i] * a[i][j] * c[j]**2 for i in range(4) for j in range(4)) == Fraction(1, 12)
    assert sum(b[i] * a[i][j] * ac[j] for i in range(4) for j in range(4)) == Fraction(1, 24)
