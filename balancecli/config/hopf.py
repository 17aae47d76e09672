"""Configs of ``balance hopf`` -> frozen :class:`HopfSpec`: the first Hopf point, for
one parameter set or along a sweep, and its branches. Errors name the key path, as in
:mod:`.common`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import controllers, models
from .common import (
    Axis,
    Choice,
    ConfigError,
    Integer,
    Number,
    _check_keys,
    _mapping,
    _number,
    _show,
    model_config,
    section,
    title_of,
)
from .system import (
    MAX_SWEEP_POINTS,
    System,
    _check_gain_ranges,
    _OfModel,
    _sweep,
    _system,
    check_crossing_scale,
)

AMPLITUDE_MAX = Number(positive=True, units="rad", hi=np.pi, why=": an angle of the body")
"""The top of the box the orbits are followed in (``hopf.branches.amplitude_max``, the
API's ``amplitude_max``; 1e300 overflowed the continuation's first guess)."""


@dataclass(frozen=True)
class OrbitOptions:
    """``hopf.branches.numerical``: continuation of the orbits
    (balancecli.numerics.bifurcation.orbits)."""

    points: int = 50  # about this many points cover the plotted box
    samples: int = 33  # initial phases per period (doubled as needed)
    floquet_degree: int = 16
    floquet_pieces: int = 4


ORBIT_FIELDS = {"points": Integer(50, lo=5, hi=1000), "samples": Integer(33, lo=9, hi=1023),
                "floquet_degree": Integer(16, lo=4, hi=64),
                "floquet_pieces": Integer(4, lo=1, hi=32)}


def _orbit_options(node, path: str) -> OrbitOptions | None:
    if node is False or node is None:
        return None
    if node is True:
        return OrbitOptions()
    node = _mapping(node, path)
    return OrbitOptions(**section(node, path, ORBIT_FIELDS))


@dataclass(frozen=True)
class HopfSpec(_OfModel):
    """The first Hopf point, for one parameter set or along a sweep, and its branches."""

    title: str
    system: System
    sweep: Axis | None
    branch_tau: tuple[float, float] | None
    branch_num: int
    published: Mapping[str, Any]
    amplitude_max: float | None = None  # plot only: top of the amplitude axis [rad]
    orbits: OrbitOptions | None = None  # numerical continuation of the periodic orbits
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT

    def points(self) -> dict[str, np.ndarray]:
        """Physical parameters at every sweep point, as arrays of one shape."""
        n = len(self.sweep.values) if self.sweep else 1
        out = {k: np.full(n, v) for k, v in self.system.values.items()}
        if self.sweep:
            out[self.sweep.name] = np.array(self.sweep.values)
        return out


PUBLISHED_KEYS = ("source", "tau_c", "f_c", "re_gamma_scaled", "re_delta_g", "re_delta_s",
                  "re_delta", "sense")


def hopf_spec(raw: Any) -> HopfSpec:
    raw, model = model_config(raw, "hopf", ("preset", "parameters", "hopf", "published",
                                            "runner"))
    sat = model.saturation_name
    hop = _mapping(raw.get("hopf", {}) or {}, "hopf")
    _check_keys(hop, ("sweep", "branches"), "hopf")
    sweep = _sweep(hop["sweep"], "hopf.sweep", model) if "sweep" in hop else None
    swept = (sweep.name,) if sweep else ()
    system = _system(model, raw, "", need=model.body + model.gains + model.limits,
                     allow_missing=swept)
    _check_gain_ranges(model, system, sweep, "hopf.sweep", "")
    check_crossing_scale(model, system, sweep, "hopf.sweep", "")
    if sat not in swept and system.values.get(sat, 1.0) <= 0:
        raise ConfigError(f"parameters.{sat}", model.saturation_message())
    branch_tau, branch_num, amplitude_max, orbits = None, 0, None, None
    if "branches" in hop:
        br = _mapping(hop["branches"], "hopf.branches")
        _check_keys(br, ("tau", "num", "amplitude_max", "numerical"), "hopf.branches")
        orbits = _orbit_options(br.get("numerical"), "hopf.branches.numerical")
        t = br.get("tau")
        if not isinstance(t, list) or len(t) != 2:
            raise ConfigError("hopf.branches.tau", "must be [tau_min, tau_max] in s")
        t0, t1 = (_number(x, "hopf.branches.tau") for x in t)
        if not 0 < t0 < t1:
            raise ConfigError("hopf.branches.tau", f"needs 0 < tau_min < tau_max (got {t})")
        num = Integer(201, lo=2, hi=MAX_SWEEP_POINTS).parse(br.get("num", 201),
                                                            "hopf.branches.num")
        branch_tau, branch_num = (t0, t1), num
        if "amplitude_max" in br:
            amplitude_max = AMPLITUDE_MAX.parse(br["amplitude_max"],
                                                "hopf.branches.amplitude_max")
        if orbits is not None and amplitude_max is None:
            raise ConfigError("hopf.branches.amplitude_max", "missing: the numerical branches "
                                                             "are followed up to it (rad)")
    published = _mapping(raw.get("published", {}) or {}, "published")
    _check_keys(published, PUBLISHED_KEYS, "published")
    n = len(sweep.values) if sweep else 1
    for key, val in published.items():
        if key == "source":
            if not isinstance(val, str):
                raise ConfigError("published.source", f"must be text (got {_show(val)})")
            continue
        if not isinstance(val, list) or len(val) != n:
            raise ConfigError(f"published.{key}", f"must be a list of {n} values (one per point)")
        for i, x in enumerate(val):
            if key == "sense":
                Choice(("super", "sub")).parse(x, f"published.sense[{i}]")
            else:
                _number(x, f"published.{key}[{i}]")
    title = title_of(raw)
    return HopfSpec(title, system, sweep, branch_tau, branch_num, dict(published),
                    amplitude_max, orbits, model.name, model.controller.name)
