"""The rules written once -- the status flags (numerics/flags.py) -- against the values
they always had."""

from __future__ import annotations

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
