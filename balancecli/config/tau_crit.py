"""Configs of ``balance tau-crit`` -> frozen :class:`TauCritSpec`: the stabilisability
limits of presets and the stability switches of fixed gains. Errors name the key path,
as in :mod:`.common`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import controllers, models
from .common import (
    Axis,
    ConfigError,
    Number,
    _boolean,
    _check_keys,
    _choice_message,
    _known,
    _mapping,
    _number,
    evaluating,
    model_config,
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

MAX_TAU_SCAN = 100.0
"""s: the longest delay range a switch scan covers (100 s takes about 7 s)."""
MIN_TAU_SCAN = 1e-3
"""s: the shortest delay range a switch scan covers (shorter than any reflex delay; a
range of 1e-300 s underflowed the scan's coefficients and ran for minutes)."""
TAU_MAX = Number(positive=True, units="s", hi=MAX_TAU_SCAN, lo=MIN_TAU_SCAN,
                 why=": delays of balance are below a few seconds")
"""The end of a switch scan (``switches.tau_max``, the API's ``tau_max``)."""


@dataclass(frozen=True)
class TauCritSpec(_OfModel):
    """Stabilisability limits for presets, and stability switches for fixed gains."""

    title: str
    systems: tuple[System, ...]
    ka: tuple[float, ...]
    numeric: bool
    switches: System | None
    tau_max: float
    sweep: Axis | None
    critical: str | None = None  # body parameter whose critical value is also given
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT


def tau_crit_spec(raw: Any) -> TauCritSpec:
    raw, model = model_config(raw, "tau-crit", ("stabilisability", "switches"))
    if "stabilisability" not in raw and "switches" not in raw:
        raise ConfigError("config", "give stabilisability (limits for presets), switches "
                                    "(for fixed gains), or both")
    systems: tuple[System, ...] = ()
    ka: tuple[float, ...] = ()
    numeric = True
    critical = None
    if "stabilisability" in raw:
        if not model.scalar:
            raise ConfigError("stabilisability", f"has closed forms for the scalar equation "
                                                 f"only; the {model.name} model has switches")
        st = _mapping(raw["stabilisability"], "stabilisability")
        _check_keys(st, ("systems", "ka", "numeric", "critical"), "stabilisability")
        names = st.get("systems", list(model.presets))
        if not isinstance(names, list) or not names:
            raise ConfigError("stabilisability.systems", "must be a non-empty list of presets")
        out = []
        for i, name in enumerate(names):
            if not _known(name, model.presets):
                raise ConfigError(f"stabilisability.systems[{i}]",
                                  _choice_message(name, model.presets))
            out.append(_system(model, {"preset": name}, f"stabilisability.systems[{i}].",
                               need=model.body))
        systems = tuple(out)
        kas = st.get("ka", [])
        if not isinstance(kas, list):
            raise ConfigError("stabilisability.ka", "must be a list of acceleration gains")
        for i, v in enumerate(kas):
            x = _number(v, f"stabilisability.ka[{i}]")
            if not -1 < x < 1:
                raise ConfigError(f"stabilisability.ka[{i}]", f"must satisfy |ka| < 1 (got {x:g})")
        ka = tuple(float(v) for v in kas)
        numeric = _boolean(st.get("numeric", True), "stabilisability.numeric")
        critical = st.get("critical")
        positive = tuple(n for n in model.body if model.parameters[n].positive)
        if critical is not None and not _known(critical, positive):
            raise ConfigError("stabilisability.critical", _choice_message(critical, positive))
    switches, tau_max, sweep = None, 0.0, None
    if "switches" in raw:
        sw = _mapping(raw["switches"], "switches")
        _check_keys(sw, ("preset", "parameters", "tau_max", "sweep"), "switches")
        sweep = (_sweep(sw["sweep"], "switches.sweep", model)
                 if "sweep" in sw else None)
        switches = _system(model, sw, "switches.", need=model.body + model.gains[:2],
                           allow_missing=(sweep.name,) if sweep else ())
        Ka = model.gains[2]
        if Ka not in switches.values and not (sweep and sweep.name == Ka):
            switches = System(switches.name, model.resolve({Ka: 0.0, **switches.values}))
        _check_gain_ranges(model, switches, sweep, "switches.sweep", "switches.")
        if "tau_max" not in sw:
            raise ConfigError("switches.tau_max", "missing (the largest delay to scan, in s)")
        tau_max = TAU_MAX.parse(sw["tau_max"], "switches.tau_max")
        if sweep is None:
            check_switches(model, switches.values, tau_max, "switches.tau_max",
                           "switches.parameters")
        else:
            check_crossing_scale(model, switches, sweep, "switches.sweep", "switches.")
    title = title_of(raw)
    return TauCritSpec(title, systems, ka, numeric, switches, tau_max, sweep, critical,
                       model.name, model.controller.name)


def check_switch_count(omega, tau_max: float, path: str) -> None:
    """At most MAX_SWEEP_POINTS stability switches up to ``tau_max``, given the crossing
    frequencies ``omega`` [rad/s]: each gives one every 2 pi / omega s of delay (2018
    eq. 3.12), so that huge gains give millions (and gigabytes) of them."""
    w = np.asarray(omega, dtype=float)
    w = w[np.isfinite(w)]
    n = float(np.sum(tau_max * w / (2 * np.pi)))
    if not n <= MAX_SWEEP_POINTS:
        raise ConfigError(path, f"would give about {n:.3g} stability switches (crossing "
                                f"frequencies up to {float(np.max(w)):.3g} rad/s), more "
                                f"than {MAX_SWEEP_POINTS}: shorten it or lower the gains")


def check_switches(model, values: Mapping, tau_max: float, path: str, where: str) -> None:
    """:func:`check_switch_count` at the crossing frequencies of ``values`` (scalars):
    the check of ``switches.tau_max`` and of the API's ``tau_max``. The frequencies of
    extreme values overflow in the crossing polynomial of several joints (to inf, which
    the count refuses, or to an OverflowError of the frequency scale at damping of
    1e300: a ConfigError at ``where``, the parameters)."""
    from ..numerics import analyses

    with evaluating(where), np.errstate(all="ignore"):
        omega = analyses.crossing_frequencies(model, values)
    check_switch_count(omega, tau_max, path)
