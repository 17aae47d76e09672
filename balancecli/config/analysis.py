"""Configs of ``balance tau-crit`` and ``balance hopf`` -> frozen specs.

Both work with physical parameters (the nonlinear terms need m g l, J and alpha, not
only their ratios): a ``preset`` and/or ``parameters`` in the names of the physical
form of the config's ``model:``). Errors name the key path, as in :mod:`.fields`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .. import controllers, models
from ..numerics.integration.integrate import METHODS
from .fields import (
    Axis,
    Boolean,
    Choice,
    ConfigError,
    Field,
    Integer,
    Number,
    Text,
    _axis,
    _boolean,
    _check_keys,
    _choice_message,
    _known,
    _mapping,
    _number,
    _show,
    controller_of,
    evaluating,
    given_parameters,
    key_of,
    model_of,
    read_yaml,
    section,
    title_of,
    without_default_controller,
)


class _OfModel:
    """What every spec of these jobs has: its model (by the name in ``model``) and a
    plain, JSON-serialisable form (stored in the output; hashed for resume)."""

    model: str

    def model_object(self) -> models.Model:
        return models.get(self.model)

    def to_dict(self) -> dict[str, Any]:
        return without_default_controller(asdict(self))  # type: ignore[call-overload]


@dataclass(frozen=True)
class System:
    """Physical parameters of one body (and possibly gains), resolved."""

    name: str
    values: Mapping[str, float]


def _system(model, raw: Mapping, path: str, need: tuple[str, ...], allow_missing=()) -> System:
    """preset + parameters -> the model's physical values, resolved (e.g. m g l)."""
    values: dict[str, float] = dict(model.defaults)
    name = ""
    preset = raw.get("preset")
    if preset is not None:
        if not _known(preset, model.presets):
            raise ConfigError(f"{path}preset", _choice_message(preset, model.presets))
        values.update(models.physical_from_preset(preset, model))
        name = preset
    params = _mapping(raw.get("parameters", {}) or {}, f"{path}parameters")
    given = given_parameters(model, params, tuple(model.parameters), f"{path}parameters")
    values = model.resolve(model.merge(values, given))
    missing = model.missing(set(values) | set(allow_missing), need)
    if missing:
        raise ConfigError(f"{path}parameters", f"missing a value for {missing[0]}"
                          if missing[0].startswith("'") else f"missing {missing[0]}")
    with evaluating(f"{path}parameters"):
        problem = model.violation(values, nonlinear=False) or model.check(values)
    if problem is not None:
        raise ConfigError(key_of(f"{path}parameters", problem[0]), problem[1])
    return System(name or "system", values)


MAX_SWEEP_POINTS = 100000
"""More sweep values (or branch points) than this is almost certainly a typo."""
MAX_TAU_SCAN = 100.0
"""s: the longest delay range a switch scan covers (100 s takes about 7 s)."""
MIN_TAU_SCAN = 1e-3
"""s: the shortest delay range a switch scan covers (shorter than any reflex delay; a
range of 1e-300 s underflowed the scan's coefficients and ran for minutes)."""
TAU_MAX = Number(positive=True, units="s", hi=MAX_TAU_SCAN, lo=MIN_TAU_SCAN,
                 why=": delays of balance are below a few seconds")
"""The end of a switch scan (``switches.tau_max``, the API's ``tau_max``)."""
MAX_STEPS = 10_000_000
"""Steps per trajectory above which a simulation is refused (at dt = tau/50, 200000
delays; hours of computing for a batch)."""
MAX_RATE = 100.0
"""rad/s: the largest initial angular velocity a simulation takes."""
AMPLITUDE_MAX = Number(positive=True, units="rad", hi=np.pi, why=": an angle of the body")
"""The top of the box the orbits are followed in (``hopf.branches.amplitude_max``, the
API's ``amplitude_max``; 1e300 overflowed the continuation's first guess)."""
MAX_LEAN = np.pi / 2
"""rad: the largest start or fall angle (a quarter turn from upright is lying down)."""
MAX_HORIZON = 3600.0
"""s: the longest horizon of a fall-risk map (each point bisects over it)."""
MAX_BISECTIONS = 40
"""Halvings of the perturbation range a basin point may take (tol >= range / 2^40)."""


def _sweep(node, path: str, model) -> Axis:
    """A sweep: an axis given as values or as start, stop, num; the actuator's limit
    must stay positive along it."""
    sweep = _axis(node, path, model.sweepable, listed=True, max_num=MAX_SWEEP_POINTS)
    if sweep.name == model.saturation_name and sweep.values.min() <= 0:
        raise ConfigError(f"{path}.values" if sweep.listed else f"{path}.start",
                          model.saturation_message())
    return sweep


def _check_gain_ranges(model, system: System, sweep: Axis | None, sweep_key: str,
                       params: str) -> None:
    """|A| < 1 and P > a at every point: otherwise there is no stable upright to lose.
    (The whole sweep at once: the model's linearisation broadcasts.)"""
    p = dict(system.values)
    if sweep is not None:
        model.set_parameter(p, sweep.name, sweep.values)
    Kp_name, _, Ka_name = model.gains
    with evaluating(f"{params}parameters"):  # the fixed values alone, then the sweep
        alone = model.violation(system.values)
    with evaluating(sweep_key if sweep else f"{params}parameters"):
        problem = alone or model.violation(p)
    if problem is not None:
        name, message = problem
        key = (sweep_key if sweep and alone is None else
               key_of(f"{params}parameters", name))
        raise ConfigError(key, message)
    if not model.scalar:
        def det(v):  # its sign and value: the sign of gains of 1e300 whose det overflows
            with evaluating(sweep_key if sweep and v is p else f"{params}parameters"):
                lin = model.linear(v)
                sign, log = np.linalg.slogdet(lin.P - lin.a)
            with np.errstate(over="ignore"):
                return np.atleast_1d(sign), np.atleast_1d(sign * np.exp(log))
        sign, d = det(p)
        if (sign <= 0).any():  # the sweep's fault if the fixed values alone pass
            key = (sweep_key if sweep and (det(system.values)[0] > 0).all() else
                   f"{params}parameters.{Kp_name}")
            raise ConfigError(key, f"needs det(Kp + K - G0) > 0: otherwise a real root >= 0 "
                                   f"stays for every delay (got det M0^-1 (Kp + K - G0) = "
                                   f"{float(d[np.argmax(sign <= 0)]):.4g} s^-4)")
    elif Kp_name in p:
        lin = model.linear(p)
        a, P = np.broadcast_arrays(np.atleast_1d(lin.a), np.atleast_1d(lin.P))
        if (P <= a).any():
            i = int(np.argmax(P <= a))
            unit = float(np.broadcast_to(model.linear({**p, Kp_name: 1.0}).P, a.shape)[i])
            Kp = float(np.broadcast_to(p[Kp_name], a.shape)[i])
            fixed = model.linear(system.values) if Kp_name in system.values else None
            alone = fixed is not None and bool(np.all(np.asarray(fixed.P) > fixed.a))
            key = sweep_key if sweep and (sweep.name == Kp_name or alone) else \
                f"{params}parameters.{Kp_name}"
            units = model.parameters[Kp_name].units.replace("N m rad-1", "N m/rad")
            raise ConfigError(key, f"needs {Kp_name} > {model.proportional_threshold_text} = "
                                   f"{float(a[i]) / unit:g} {units} (P > a): below it a real "
                                   f"root >= 0 stays for every delay (got {Kp:g})")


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
    raw = _mapping(raw if raw is not None else {}, "config")
    _check_keys(raw, ("title", "model", "controller", "preset", "parameters", "hopf", "published",
                      "runner"),
                "")
    model = model_of(raw, "hopf")
    controller = controller_of(raw, model, "hopf")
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
                    amplitude_max, orbits, model.name, controller)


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
    raw = _mapping(raw if raw is not None else {}, "config")
    _check_keys(raw, ("title", "model", "controller", "stabilisability", "switches"), "")
    model = model_of(raw, "tau-crit")
    controller = controller_of(raw, model, "tau-crit")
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
                       model.name, controller)


def check_crossing_scale(model, system: System, sweep: Axis | None, sweep_key: str,
                         params: str) -> None:
    """A model of several joints: its crossings (the Hopf points, the switches) are found
    in units of a frequency scale of the equation, whose square overflows at damping of
    1e300 (a task's OverflowError in balance hopf and in a tau-crit sweep): a
    ConfigError at the fixed parameters, or at the sweep if they alone pass, as
    :func:`check_switches` refuses it. The whole sweep at once (the scale of stacked
    matrices is their largest)."""
    if model.scalar:
        return
    from ..numerics import analyses

    p = dict(system.values)
    if sweep is not None:
        model.set_parameter(p, sweep.name, sweep.values)
    with evaluating(f"{params}parameters"), np.errstate(all="ignore"):
        analyses.frequency_scale(model, system.values)
    with evaluating(sweep_key if sweep else f"{params}parameters"), np.errstate(all="ignore"):
        analyses.frequency_scale(model, p)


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


def load(path, overrides, builder):
    """Read, override and validate a config with ``builder`` -> (text, spec)."""
    from .fields import apply_overrides

    text, doc = read_yaml(path)
    return text, builder(apply_overrides(doc, overrides or []))


DEFAULT_FALL_ANGLE = 0.5
"""rad (about 29 degrees): far beyond the small angles the analysis is about, yet well
before the spurious equilibrium near 1.15 rad where the passive spring k_t phi balances
m g l sin(phi) for the presets; growth past it is a fall."""

FALL_ANGLE = Number(DEFAULT_FALL_ANGLE, positive=True, units="rad", hi=MAX_LEAN,
                    why=": a quarter turn (pi/2) from upright is lying down")
"""A fall angle [rad], of ``simulate`` and of ``basin`` alike (and of the API's keyword)."""

MAX_SAMPLES = 5e8
"""Samples (times x trajectories x 4 variables) above which a run is refused (~4 GB)."""


@dataclass(frozen=True)
class SimulateSpec(_OfModel):
    """Time histories of the saturated or dead-zone PDA model for a batch of starts."""

    title: str
    system: System
    t_end: float
    steps_per_delay: int
    dt_requested: float | None
    phi0: tuple[float, ...]
    dphi0: float
    geometric: bool
    deadzone: tuple[float, float, float] | None
    fall_angle: float
    method: str
    every: int
    vary: Axis | None = None
    zoom: tuple[float, float] | None = None  # plot only: a time window drawn beside [s]
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT

    def trajectories(self) -> dict[str, np.ndarray]:
        """Per trajectory: phi0 and the varied parameter (outer product, phi0 fastest)."""
        vals = self.vary.values if self.vary else (np.nan,)
        grid_v, grid_p = np.meshgrid(np.array(vals), np.array(self.phi0), indexing="ij")
        out = {"phi0": grid_p.ravel()}
        if self.vary:
            out[self.vary.name] = grid_v.ravel()
        return out

    @property
    def dt(self) -> float:
        return self.system.values["tau"] / self.steps_per_delay

    @property
    def size(self) -> int:
        """The number of trajectories."""
        return len(self.phi0) * (len(self.vary.values) if self.vary else 1)


@dataclass(frozen=True)
class JointSimulateSpec(_OfModel):
    """Time histories of a model of several joints (the ankle-hip model) for a batch of
    starts: the history theta = theta0 on [-tau, 0), theta'(0) = dtheta0 (a push)."""

    title: str
    system: System
    t_end: float
    steps_per_delay: int
    dt_requested: float | None
    theta0: tuple[tuple[float, ...], ...]
    dtheta0: tuple[tuple[float, ...], ...]
    fall_angle: float
    every: int
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT

    def trajectories(self) -> dict[str, np.ndarray]:
        """Per trajectory (first axis): theta0 and dtheta0 (joints last)."""
        return {"theta0": np.array(self.theta0), "dtheta0": np.array(self.dtheta0)}

    @property
    def dt(self) -> float:
        return self.system.values["tau"] / self.steps_per_delay

    @property
    def size(self) -> int:
        return len(self.theta0)


SIMULATE_FIELDS = {
    "t_end": Number(positive=True, missing="the end time, in s"),
    "dt": Number(None, positive=True), "steps_per_delay": Integer(50, hi=100000),
    "phi0": Field([0.01]), "dphi0": Number(0.0), "geometric": Boolean(True),
    "deadzone": Field(None), "fall_angle": FALL_ANGLE,
    "method": Choice(METHODS, "rk4"), "every": Integer(1), "vary": Field(None)}


def simulate_spec(raw: Any) -> SimulateSpec | JointSimulateSpec:
    raw = _mapping(raw if raw is not None else {}, "config")
    _check_keys(raw, ("title", "model", "controller", "preset", "parameters", "simulate", "plot",
                      "runner"),
                "")
    model = model_of(raw, "simulate")
    controller = controller_of(raw, model, "simulate")
    if not model.scalar:
        return _joint_simulate_spec(raw, model, controller)
    Ka, sat = model.gains[2], model.saturation_name
    system = _system(model, raw, "", need=model.body + model.gains[:2] + ("tau",))
    v = dict(system.values)
    v.setdefault(Ka, 0.0)
    v.setdefault(sat, float("inf"))
    system = System(system.name, v)
    with evaluating("parameters"):
        A = float(model.linear(v).A)
    if abs(A) >= 1:
        text = model.acceleration_gain_text()
        raise ConfigError(f"parameters.{Ka}", f"needs |{text}| < 1: the neutral equation has "
                                              f"infinitely many unstable roots otherwise (got "
                                              f"{text} = {A:g})")
    if v[sat] <= 0:
        raise ConfigError(f"parameters.{sat}", model.saturation_message())
    raw_sim = _mapping(raw.get("simulate", {}) or {}, "simulate")
    sim = section(raw_sim, "simulate", SIMULATE_FIELDS)
    t_end = sim["t_end"]
    tau = v["tau"]
    dt, steps = _step(raw_sim, sim, tau)
    phi0 = leans(sim["phi0"], "simulate.phi0")
    dphi0, geometric = sim["dphi0"], sim["geometric"]
    if abs(dphi0) > MAX_RATE:
        raise ConfigError("simulate.dphi0", f"must be within +-{MAX_RATE:g} rad/s (got "
                                            f"{dphi0:g})")
    deadzone = deadzone_of(sim["deadzone"], "simulate.deadzone")
    fall, method, every = sim["fall_angle"], sim["method"], sim["every"]
    vary = (_sweep(sim["vary"], "simulate.vary", model)
            if sim["vary"] is not None else None)
    if vary is not None:
        _check_gain_ranges(model, system, vary, "simulate.vary", "")
    n_traj = len(phi0) * (len(vary.values) if vary else 1)
    _check_size(t_end, tau / steps, every, n_traj * 4)
    title = title_of(raw)
    zoom = None
    plot = _mapping(raw.get("plot", {}) or {}, "plot")
    _check_keys(plot, ("zoom",), "plot")
    if "zoom" in plot:
        z = plot["zoom"]
        if not isinstance(z, list) or len(z) != 2:
            raise ConfigError("plot.zoom", "must be [t0, t1], a time window in s")
        t0, t1 = (_number(x, "plot.zoom") for x in z)
        if not 0 <= t0 < t1 <= t_end:
            raise ConfigError("plot.zoom", f"needs 0 <= t0 < t1 <= t_end = {t_end:g} s (got "
                                           f"[{t0:g}, {t1:g}])")
        zoom = (t0, t1)
    return SimulateSpec(str(title), system, t_end, int(steps), dt, tuple(phi0), dphi0,
                        geometric, deadzone, fall, str(method), int(every), vary, zoom,
                        model.name, controller)


def leans(node, path: str) -> list[float]:
    """Starting leans phi0 [rad]: a number or a non-empty list of numbers within
    +-pi/2 rad."""
    phi0 = node if isinstance(node, list) else [node]
    if not phi0:
        raise ConfigError(path, "must be a number or a non-empty list of numbers")
    phi0 = [_number(x, f"{path}[{i}]") for i, x in enumerate(phi0)]
    for i, x in enumerate(phi0):
        if abs(x) > MAX_LEAN:
            raise ConfigError(f"{path}[{i}]", f"must be a lean within +-pi/2 rad (got {x:g})")
    return phi0


def deadzone_of(node, path: str) -> tuple[float, float, float] | None:
    """A dead zone ``{phi, dphi, ddphi}`` of sensory thresholds (each >= 0), or None."""
    if node is None:
        return None
    dz = _mapping(node, path)
    _check_keys(dz, ("phi", "dphi", "ddphi"), path)
    vals = []
    for key in ("phi", "dphi", "ddphi"):
        x = _number(dz.get(key, 0.0), f"{path}.{key}")
        if x < 0:
            raise ConfigError(f"{path}.{key}", f"a sensory threshold must be >= 0 (got {x:g})")
        vals.append(x)
    return (vals[0], vals[1], vals[2])


def _step(raw_sim: Mapping, sim: Mapping, tau: float,
          path: str = "simulate.") -> tuple[float | None, int]:
    """(dt requested, steps per delay) from ``simulate.dt`` or ``steps_per_delay``."""
    if "dt" in raw_sim and "steps_per_delay" in raw_sim:
        raise ConfigError(f"{path}dt", "give dt or steps_per_delay, not both")
    if sim["dt"] is None:
        return None, sim["steps_per_delay"]
    dt = sim["dt"]
    if tau / dt > MAX_STEPS:
        raise ConfigError(f"{path}dt", f"must be at least tau / {MAX_STEPS:.0e} = "
                                         f"{tau / MAX_STEPS:.3g} s (got {dt:g})")
    if dt > tau:
        raise ConfigError(f"{path}dt", f"must not exceed the delay tau = {tau:g} s "
                                         f"(got {dt:g})")
    return dt, max(1, round(tau / dt))


def _check_size(t_end: float, h: float, every: int, series: int,
                path: str = "simulate.") -> None:
    """Refuse a run that would store too much or take too many steps."""
    samples = (t_end / h / every + 1) * series
    if samples > MAX_SAMPLES:
        gib = samples * 8 / 2**30
        size = f"{gib:.1f}" if gib < 1e6 else f"{gib:.3g}"  # never hundreds of digits
        raise ConfigError(path.rstrip(".") or "t_end",
                          f"would store {samples:.3g} samples (about {size} GiB); "
                          + (f"raise {path}every or shorten {path}t_end" if path
                             else "shorten t_end or take a larger dt"))
    if t_end / h > MAX_STEPS:
        raise ConfigError(f"{path}t_end", f"would take {t_end / h:.3g} steps per "
                                            f"trajectory (at most {MAX_STEPS:.0e}); shorten it "
                                            f"or take fewer steps per delay")


JOINT_SIMULATE_FIELDS = {
    "t_end": SIMULATE_FIELDS["t_end"], "dt": SIMULATE_FIELDS["dt"],
    "steps_per_delay": SIMULATE_FIELDS["steps_per_delay"], "theta0": Field(None),
    "dtheta0": Field(None), "fall_angle": SIMULATE_FIELDS["fall_angle"],
    "every": SIMULATE_FIELDS["every"]}


def _joint_vectors(node, path: str, m: int, bound: float, units: str,
                   one: bool = False) -> list[tuple]:
    """One vector of m joint values ``[.., ..]`` or (unless ``one``) a list of them, each
    within +-bound."""
    if node is None:
        return [(0.0,) * m]
    listed = isinstance(node, list) and bool(node) and isinstance(node[0], list)
    if listed and one:
        raise ConfigError(path, f"must be one list of {m} values, one per joint (got a list "
                                f"of lists)")
    rows = node if listed else [node]
    out = []
    for i, row in enumerate(rows):
        where = f"{path}[{i}]" if listed else path
        if not isinstance(row, list) or len(row) != m:
            got = f"a list of {len(row)}" if isinstance(row, list) else _show(row)
            raise ConfigError(where, f"must be a list of {m} values, one per joint" +
                              ("" if one else ", or a list of such lists") + f" (got {got})")
        vals = tuple(_number(x, f"{where}[{j}]") for j, x in enumerate(row))
        for j, x in enumerate(vals):
            if abs(x) > bound:
                raise ConfigError(f"{where}[{j}]", f"must be within +-{bound:g}"
                                                   f"{' ' + units if units else ''} (got {x:g})")
        out.append(vals)
    return out


def _joint_simulate_spec(raw: Mapping, model, controller: str) -> JointSimulateSpec:
    """``balance simulate`` for a model of several joints: the body, the gain matrices and
    the limits (default inf: linear actuators); per trajectory ``theta0`` (a constant
    history) and ``dtheta0`` (initial joint velocities: a push). Lists of one entry
    stand for every trajectory."""
    _check_keys(raw, ("title", "model", "controller", "preset", "parameters", "simulate",
                      "runner"), "")
    system = _system(model, raw, "", need=model.body + model.gains[:2] + ("tau",))
    v = model.resolve({model.gains[2]: 0.0, **{k: float("inf") for k in model.limits},
                       **system.values})
    with evaluating("parameters"):
        problem = model.violation(v)
    if problem is not None:
        raise ConfigError(key_of("parameters", problem[0]), problem[1])
    system = System(system.name, v)
    raw_sim = _mapping(raw.get("simulate", {}) or {}, "simulate")
    for key, instead in (("phi0", "theta0"), ("dphi0", "dtheta0")):
        if key in raw_sim:
            raise ConfigError(f"simulate.{key}", f"the {model.name} model has one angle per "
                                                 f"joint: give simulate.{instead}")
    for key in ("vary", "deadzone", "geometric", "method"):
        if key in raw_sim:
            raise ConfigError(f"simulate.{key}", f"is not available for the {model.name} "
                                                 f"model (valid: "
                                                 f"{', '.join(JOINT_SIMULATE_FIELDS)})")
    sim = section(raw_sim, "simulate", JOINT_SIMULATE_FIELDS)
    m, tau = model.joints, v["tau"]
    dt, steps = _step(raw_sim, sim, tau)
    theta0 = _joint_vectors(sim["theta0"], "simulate.theta0", m, MAX_LEAN, "rad")
    dtheta0 = _joint_vectors(sim["dtheta0"], "simulate.dtheta0", m, MAX_RATE, "rad/s")
    if len(theta0) != len(dtheta0) and 1 not in (len(theta0), len(dtheta0)):
        raise ConfigError("simulate.dtheta0", f"must give one vector or one per theta0 "
                                              f"({len(theta0)}; got {len(dtheta0)})")
    n = max(len(theta0), len(dtheta0))
    theta0, dtheta0 = theta0 * (n // len(theta0)), dtheta0 * (n // len(dtheta0))
    _check_size(sim["t_end"], tau / steps, sim["every"], n * 4 * m)
    return JointSimulateSpec(title_of(raw), system, sim["t_end"], int(steps), dt,
                             tuple(theta0), tuple(dtheta0), sim["fall_angle"],
                             int(sim["every"]), model.name, controller)


PERTURBATIONS = {"lean": "rad", "push": "rad s-1", "pulse": "N m"}
"""Shapes: a constant lean phi0 on [-tau, 0] (2018 fig 7); a push (upright history,
initial angular velocity v0); an external pulse (a torque for the single-link model:
its units are the model's ``pulse``) during quiet standing."""
MIN_HORIZON_DELAYS = 10
"""The horizon must span at least this many delays: a fall after one sway (fig 7) takes
several, and the lingering near the unstable orbit many more."""
DEFAULT_HORIZON = 60.0
"""s. Near the basin boundary trajectories linger by the unstable orbit, escaping at its
Floquet rate (about 0.09 1/s at 2018 fig 7's point): a horizon H misses falls slower
than H, overestimating the critical size by about amplitude x exp(-rate H) (docs/method.md)."""


@dataclass(frozen=True)
class BasinSpec(_OfModel):
    """Critical perturbation over a grid of two parameters (``balance basin``)."""

    title: str
    system: System
    x: Axis
    y: Axis
    shape: str
    size_range: tuple[float, float]
    tol: float
    duration: float  # pulse length [s] (pulse only)
    horizon: float
    fall_angle: float
    steps_per_delay: int
    ladder: int
    marker: tuple[float, float, str] | None
    orbit_row: float | None  # y value of the row compared with the unstable orbit
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT
    direction: tuple[float, ...] = ()  # several joints: the perturbation's joint vector

    def points(self, part: slice = slice(None)) -> dict[str, np.ndarray]:
        """Physical parameters at the grid points ``part`` of the flattened grid (the
        delay axis, if any, slowest, so that a task's trajectories share similar steps),
        plus their grid indices ``iy``, ``ix``. Only that part is built."""
        ny, nx = self.y.num, self.x.num
        r = range(ny * nx)[part]
        k = np.arange(r.start, r.stop, r.step)
        if self.x.name == "tau":  # Fortran order: x (the delay) slowest
            ix, iy = np.divmod(k, ny)
        else:
            iy, ix = np.divmod(k, nx)
        out = {key: np.full(k.size, v) for key, v in self.system.values.items()}
        for axis, idx in ((self.x, ix), (self.y, iy)):
            self.model_object().set_parameter(out, axis.name, axis.values[idx])
        out["iy"], out["ix"] = iy, ix
        return out

    def row(self, y: float) -> dict[str, float]:
        """Physical parameters with the y axis at ``y`` (the x parameter left as fixed)."""
        out = dict(self.system.values)
        self.model_object().set_parameter(out, self.y.name, y)
        return out


def _check_corners(model, values: Mapping, axes) -> None:
    """|A| < 1 at every corner of a grid of (Axis, key path) pairs: the corner values
    bound A, which is monotone in each parameter. The error names the axis end (or the
    fixed parameter) that takes A out of range."""
    moves = (model.gains[2], *model.aliases, *model.acceleration_gain_depends)
    if model.gains[2] not in values and not any(model.stem(a.name) in moves for a, _ in axes):
        return
    if not model.scalar:  # a spectral radius need not be monotone: every value on the grid
        movers = [(a, key) for a, key in axes if model.stem(a.name) in moves]
        with evaluating(movers[-1][1] if movers else "parameters"):
            rho = max((_largest_gain(model, values, movers, part)
                       for part in _grid_parts(*(a.num for a, _ in movers))), default=None)
        if rho is not None and rho >= 1:
            text = model.acceleration_gain_text()
            raise ConfigError(movers[-1][1] if movers else f"parameters.{model.gains[2]}",
                              f"needs {text} < 1 on the whole grid: otherwise the upright "
                              f"is never stable (got {rho:g})")
        return
    ends = [((a.start, f"{key}.start"), (a.stop, f"{key}.stop")) for a, key in axes]
    for (xv, xk) in ends[0]:
        for (yv, yk) in ends[1]:
            p = dict(values)
            model.set_parameter(p, axes[0][0].name, xv)
            model.set_parameter(p, axes[1][0].name, yv)
            A = float(np.asarray(model.acceleration_gain(p)))
            if abs(A) >= 1:
                moved = [k for (a, _), k in zip(axes, (xk, yk)) if a.name in moves]
                text = model.acceleration_gain_text()
                raise ConfigError(moved[-1] if moved else f"parameters.{model.gains[2]}",
                                  f"needs |{text}| < 1 on the whole axis: |A| >= 1 never has "
                                  f"a stable upright position (got A = {A:g})")


GRID_CHECK_POINTS = 2**20
"""Grid points a check evaluates at most at once: a check never holds the whole grid
(a 20001 x 20001 grid of one float is 3 GiB)."""


def _grid_parts(*nums: int):
    """Index blocks covering the grid of the axes' ``nums`` (one axis, two, or none),
    each of at most :data:`GRID_CHECK_POINTS` points: tuples of ranges per axis."""
    if not nums:
        yield ()
        return
    if len(nums) == 1:
        for i in range(0, nums[0], GRID_CHECK_POINTS):
            yield (range(i, min(i + GRID_CHECK_POINTS, nums[0])),)
        return
    rows = max(1, GRID_CHECK_POINTS // nums[0])
    for j in range(0, nums[1], rows):
        yield range(nums[0]), range(j, min(j + rows, nums[1]))


def _largest_gain(model, values: Mapping, movers, part) -> float:
    """The largest acceleration gain (spectral radius) on one block of the grid of the
    axes that move it (the other axis does not change it: it is not evaluated)."""
    p = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    grids = np.meshgrid(*(a.values[r.start:r.stop] for (a, _), r in zip(movers, part)))
    for (a, _), g in zip(movers, grids):
        model.set_parameter(p, a.name, g)
    return float(np.max(model.acceleration_gain(p)))


def _corners(model, values: Mapping, axes) -> list[dict]:
    """The parameters at the four corners of a map's grid of two axes."""
    out = []
    for xv in (axes[0].start, axes[0].stop):
        for yv in (axes[1].start, axes[1].stop):
            p = dict(values)
            model.set_parameter(p, axes[0].name, xv)
            model.set_parameter(p, axes[1].name, yv)
            out.append(p)
    return out


def _check_size_range(model, shape: str, hi: float, duration: float, fall: float,
                      points, path: str) -> None:
    """The largest perturbation of a map within what a start may be: a lean below the
    fall angle [rad], a push at most :data:`MAX_RATE` [rad/s] (as ``simulate.dphi0``), a
    pulse that gives the body at most that rate, pulse x duration x its angular
    acceleration per unit pulse (:meth:`Model.pulse_acceleration`; largest over
    ``points``, parameter sets that bound the map's). Beyond, a trajectory leaves the
    range the fall angle and the step were chosen for (a push of 1e300 rad/s overflows
    in the first step: a "fall" that says nothing about balance)."""
    if shape == "lean" and hi >= fall:
        raise ConfigError(path, f"the largest lean must be below the fall angle {fall:g} rad "
                                f"(got {hi:g})")
    if shape == "push" and hi > MAX_RATE:
        raise ConfigError(path, f"the largest push must be at most {MAX_RATE:g} rad/s, the "
                                f"largest initial rate of a simulation (got {hi:g})")
    if shape == "pulse":
        with evaluating(path):
            per_unit = max(float(np.max(np.abs(model.pulse_acceleration(1.0, p))))
                           for p in points)
        rate = hi * duration * per_unit
        if not rate <= MAX_RATE:
            units = model.pulse.units
            raise ConfigError(path, f"the largest pulse must be at most "
                                    f"{MAX_RATE / (duration * per_unit):.3g} {units}: over "
                                    f"{duration:g} s it gives the body up to {rate:.3g} rad/s, "
                                    f"more than the largest push, {MAX_RATE:g} rad/s (got "
                                    f"{hi:g} {units})")


def perturbation_of(model, bas: Mapping, tau_max: float, points, top: str = "basin.",
                    inner: str = "basin.perturbation.") -> dict[str, Any]:
    """The perturbation of a fall-risk map and how each point is decided: ``bas`` holds
    ``perturbation`` (shape, range, tol, duration, direction), ``horizon``,
    ``fall_angle``, ``steps_per_delay`` and ``ladder``; ``tau_max`` [s] is the longest
    delay of the map, ``points`` parameter sets that bound its pulse accelerations (the
    grid's corners, or the points themselves); ``top`` and ``inner`` prefix the key
    paths of the errors (the Python API names its keywords alone)."""
    per = _mapping(bas["perturbation"], inner.rstrip(".") or "perturbation")
    _check_keys(per, ("shape", "range", "tol", "duration") + (("direction",) if not model.scalar
                                                              else ()), inner.rstrip("."))
    shape = per.get("shape", "lean")
    if not _known(shape, PERTURBATIONS):
        raise ConfigError(f"{inner}shape", _choice_message(shape, PERTURBATIONS))
    direction: tuple[float, ...] = ()
    if not model.scalar:
        if shape == "pulse":
            raise ConfigError(f"{inner}shape", f"must be lean or push for the {model.name} "
                                               f"model (got pulse)")
        default = [1.0] + [0.0] * (model.joints - 1) if shape == "lean" else \
            [1.0, -1.0] + [0.0] * (model.joints - 2)
        direction = _joint_vectors(per.get("direction", default), f"{inner}direction",
                                   model.joints, 1e3, "", one=True)[0]
        if max(abs(d) for d in direction) != 1:
            raise ConfigError(f"{inner}direction", f"must have largest entry +-1 (the size is "
                                                   f"that joint's; got {list(direction)})")
    units = model.pulse.units if shape == "pulse" else PERTURBATIONS[shape]
    rng = per.get("range")
    if not isinstance(rng, list) or len(rng) != 2:
        raise ConfigError(f"{inner}range", f"must be [smallest, largest] size to try, in "
                                           f"{units}")
    lo, hi = (_number(v, f"{inner}range") for v in rng)
    if lo < 0 or hi <= lo:
        raise ConfigError(f"{inner}range", f"needs 0 <= smallest < largest (got [{lo:g}, "
                                           f"{hi:g}] {units})")
    duration = 0.0
    if shape == "pulse":
        if "duration" not in per:
            raise ConfigError(f"{inner}duration", "missing: the pulse length in s")
        duration = _number(per["duration"], f"{inner}duration")
        if duration <= 0:
            raise ConfigError(f"{inner}duration", f"must be positive (got {duration:g})")
    elif "duration" in per:
        raise ConfigError(f"{inner}duration", "only a pulse has a duration")
    fall = FALL_ANGLE.parse(bas.get("fall_angle", DEFAULT_FALL_ANGLE), f"{top}fall_angle")
    _check_size_range(model, shape, hi, duration, fall, points, f"{inner}range")
    tol = _number(per.get("tol", 1e-4 * (hi - lo) / 0.2), f"{inner}tol")
    if not (hi - lo) / 2**MAX_BISECTIONS <= tol < hi - lo:
        raise ConfigError(f"{inner}tol", f"must be below the range width {hi - lo:g} and at "
                                         f"least width / 2^{MAX_BISECTIONS} (got {tol:g})")
    horizon = Number(units="s", hi=MAX_HORIZON).parse(bas.get("horizon", DEFAULT_HORIZON),
                                                       f"{top}horizon")
    if horizon < MIN_HORIZON_DELAYS * tau_max:
        raise ConfigError(f"{top}horizon", f"must be at least {MIN_HORIZON_DELAYS} delays "
                                           f"({MIN_HORIZON_DELAYS * tau_max:g} s here): a fall "
                                           f"takes several sways (got {horizon:g} s)")
    if horizon < duration:
        raise ConfigError(f"{top}horizon", f"must exceed the pulse duration {duration:g} s")
    ints = {key: Integer(default, lo=lo_i, hi=hi_i).parse(bas.get(key, default), f"{top}{key}")
            for key, default, lo_i, hi_i in (("steps_per_delay", 20, 4, 400), ("ladder", 4, 1, 64))}
    return {"shape": str(shape), "range": (lo, hi), "tol": tol, "duration": duration,
            "direction": direction, "horizon": horizon, "fall_angle": fall, **ints}


def basin_spec(raw: Any) -> BasinSpec:
    raw = _mapping(raw if raw is not None else {}, "config")
    _check_keys(raw, ("title", "model", "controller", "preset", "parameters", "basin", "runner"),
                "")
    model = model_of(raw, "basin")
    controller = controller_of(raw, model, "basin")
    bas = _mapping(raw.get("basin", {}) or {}, "basin")
    keys = ("x", "y", "perturbation", "horizon", "fall_angle", "steps_per_delay", "ladder",
            "marker", "compare_orbits")
    _check_keys(bas, keys, "basin")
    for key in ("x", "y", "perturbation"):
        if key not in bas:
            raise ConfigError(f"basin.{key}", "missing (a basin map needs x, y and perturbation)")
    names = model.axis_names()
    x, y = _axis(bas["x"], "basin.x", names), _axis(bas["y"], "basin.y", names)
    targets = {model.aliases.get(n, n) for n in (x.name, y.name)}
    if x.name == y.name or len(targets) < 2:
        raise ConfigError("basin.y.name", f"must differ from basin.x.name ({x.name})")
    sat = model.saturation_name
    system = _system(model, raw, "", need=model.body + model.gains + model.limits + ("tau",),
                     allow_missing=tuple({x.name, y.name} | targets))
    with evaluating("parameters"):
        problem = model.violation(system.values)
    if problem is not None:
        raise ConfigError(key_of("parameters", problem[0]), problem[1])
    _check_corners(model, system.values, ((x, "basin.x"), (y, "basin.y")))
    for axis, key in ((x, "basin.x"), (y, "basin.y")):
        if axis.name == sat and axis.start <= 0:
            raise ConfigError(f"{key}.start", model.saturation_message())
    tau_max = max(x.stop if x.name == "tau" else 0, y.stop if y.name == "tau" else 0,
                  system.values.get("tau", 0))
    per = perturbation_of(model, bas, tau_max, _corners(model, system.values, (x, y)))
    shape, (lo, hi) = per["shape"], per["range"]
    marker = None
    if "marker" in bas:
        mk = _mapping(bas["marker"], "basin.marker")
        _check_keys(mk, ("x", "y", "label"), "basin.marker")
        marker = (_number(mk.get("x"), "basin.marker.x"), _number(mk.get("y"), "basin.marker.y"),
                  Text("", what="text").parse(mk.get("label", "") or "", "basin.marker.label")
                  if mk.get("label") not in (None, "") else "")
    orbit_row = None
    if "compare_orbits" in bas:
        co = _mapping(bas["compare_orbits"], "basin.compare_orbits")
        _check_keys(co, ("y",), "basin.compare_orbits")
        if x.name != "tau" or shape != "lean":
            raise ConfigError("basin.compare_orbits", "needs x = tau and a lean perturbation "
                                                      "(the orbits are continued in tau)")
        if not model.scalar:
            raise ConfigError("basin.compare_orbits", f"compares the orbit's amplitude with a "
                                                      f"lean of one joint; not for the "
                                                      f"{model.name} model")
        orbit_row = _number(co.get("y"), "basin.compare_orbits.y")
        if not y.start <= orbit_row <= y.stop:
            raise ConfigError("basin.compare_orbits.y", f"must lie on the y axis "
                                                        f"[{y.start:g}, {y.stop:g}]")
    title = title_of(raw)
    return BasinSpec(title, system, x, y, shape, (lo, hi), per["tol"], per["duration"],
                     per["horizon"], per["fall_angle"], per["steps_per_delay"], per["ladder"],
                     marker, orbit_row, model=model.name, controller=controller,
                     direction=per["direction"])
