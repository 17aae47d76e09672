"""Properties of the Python API: arbitrary arguments never break its promises, and the
fall-risk map's critical perturbation is the basin job's.

The property test (hypothesis) drives every public API function -- the single-link
shortcuts and every analysis of ``balancecli.model(name)`` for every model -- with one
or two arguments replaced by arbitrary values (floats with inf, nan, huge and negative
ones; integers of any size; wrong shapes; wrong types; a parameter left out) and asserts:
a result within a time bound, with NaN only where it is documented (next to a status
flag that says why), or a ``ValueError`` (the configs' ``ConfigError``) of one line that
names an argument. Never another exception. ``make test`` runs a short, derandomised
budget; ``make test-slow`` many more examples (the ``slow`` marker).
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import balancecli
from balancecli.cli import main
from balancecli.config import ConfigError
from balancecli.jobs import basin

from ..jobs.test_basin import BASIN
from .test_api_validation import AH, SL, ST, deadline

LINEAR = dict(a=2.15, P=20.0, D=3.3, A=0.4, tau=0.2, b=0.0)
HOPF = {k: v for k, v in SL.items() if k != "tau"}

BOUND = 60.0
"""s of CPU time: no call may take longer (the valid ones here take well under a second or two; a
hang is what the bound catches)."""
FAST = settings(max_examples=80, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))
"""``make test``: a fixed sample, about 20 s on 2 cores."""
SLOW = settings(max_examples=1500, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))
"""``make test-slow``: random samples, many more."""

WORK = ("t_end", "dt", "horizon", "steps_per_delay", "tol")
"""The keywords that set the amount of work stay at cheap values: valid ones may ask for
minutes and gigabytes, as in a config (10^7 steps, 5e8 samples); their bounds are the
bad-input matrix's (tests/interface/test_api_validation.py)."""
MISSING = object()
"""Leave the argument out (a parameter of the model: the analysis must name it)."""


def _methods(name: str, params: dict, start: dict) -> list[tuple]:
    """(label, call(params, kw), params, kw, keys that stay as given) per analysis."""

    def method(m, **fixed):
        return lambda p, kw: getattr(balancecli.model(name, **p), m)(**fixed, **kw)

    linear = [(f"{name}.{m}", method(m), params, {}, ()) for m in
              ("rightmost_root", "spectral_abscissa", "count_unstable", "status",
               "neutral_bound")]
    return linear + [
        (f"{name}.critical_delays", method("critical_delays"), params, {"tau_max": 1.0}, ()),
        (f"{name}.hopf", method("hopf"), params, {}, ()),
        (f"{name}.hopf_generic", method("hopf_generic"), params, {}, ()),
        (f"{name}.continue_orbits", method("continue_orbits"), params,
         {"p_range": (0.05, 0.09), "amplitude_max": 0.01, "points": 5}, ()),
        (f"{name}.simulate", method("simulate"), params, {"t_end": 0.5, **start}, WORK),
        (f"{name}.critical_perturbation", method("critical_perturbation"), params,
         {"shape": "push", "range": (0.0, 1.0), "tol": 0.05, "horizon": 3.0,
          "steps_per_delay": 4, "ladder": 1}, WORK),
    ]


def _shortcut(f):
    return lambda p, kw: f(**kw)


TARGETS = [
    *(( f"balancecli.{f.__name__}", _shortcut(f), {}, dict(LINEAR), ()) for f in (
        balancecli.rightmost_root, balancecli.spectral_abscissa, balancecli.count_unstable,
        balancecli.status)),
    ("balancecli.neutral_bound", _shortcut(balancecli.neutral_bound), {},
     {"A": 0.4, "tau": 0.2}, ()),
    ("balancecli.critical_delays", _shortcut(balancecli.critical_delays), {},
     {**{k: v for k, v in LINEAR.items() if k != "tau"}, "tau_max": 1.0}, ()),
    ("balancecli.hopf", _shortcut(balancecli.hopf), {}, dict(HOPF), ()),
    ("balancecli.simulate", _shortcut(balancecli.simulate), {},
     {**SL, "phi0": 0.01, "t_end": 1.0}, WORK),
    ("balancecli.continue_orbits", _shortcut(balancecli.continue_orbits), {},
     {**HOPF, "p_range": (0.1, 0.2), "amplitude_max": 0.01, "points": 5}, ()),
    ("balancecli.model", lambda p, kw: balancecli.model(**kw), {},
     {"name": "stick", "form": "physical", **ST}, ()),
    *_methods("single-link", SL, {"phi0": 0.01}),
    *_methods("stick", ST, {"phi0": 0.01}),
    *_methods("ankle-hip", AH, {"theta0": [0.01, 0.0]}),
]

FLOATS = st.floats(allow_nan=True, allow_infinity=True)
ARBITRARY = st.one_of(
    st.sampled_from([0, -1, 1, 0.5, 2.0, 1e-300, -1e-300, 1e300, -1e300, np.inf, -np.inf,
                     np.nan, 10**400, True, False, None, "x", "", [], [1.0, 2.0, 3.0],
                     [[1.0, 2.0], [3.0]], {}, 1j, (0.1, 0.2), [0.01, 0.0], "lean", "push",
                     "pulse", "tau", "Ka", "rk4", "stick", "zhang2018", MISSING]),
    FLOATS,
    st.integers(-10**20, 10**20),
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=2, max_side=3),
               elements=FLOATS),
    st.lists(FLOATS, max_size=3),
    st.text(max_size=2),
)


def names_one(exc: ValueError, args) -> bool:
    """The error names an argument: its key path does, or its text (quoted, or as a word
    for a name longer than one letter, which a word of English might be)."""
    path = exc.path if isinstance(exc, ConfigError) else ""
    text = str(exc)

    def word(a, where):
        return re.search(rf"(?<![A-Za-z_]){re.escape(a)}(?![A-Za-z_0-9])", where)
    return any(word(a, path) or f"'{a}'" in text or (len(a) > 1 and word(a, text))
               for a in args)


def finite_where(ok, *arrays) -> bool:
    ok = np.asarray(ok)
    return all(np.isfinite(np.asarray(x, dtype=complex)[ok]).all() for x in arrays)


def check_result(label: str, r, call) -> None:
    """No NaN presented as a result: NaN only where a status flag (or the documented
    |A| >= 1) says why."""
    kind = label.rsplit(".", 1)[-1]
    if kind in ("rightmost_root", "spectral_abscissa", "count_unstable", "status"):
        st_ = np.asarray(call("status"))
        assert np.isin(st_, range(5)).all()
        sa = np.asarray(call("spectral_abscissa"))
        assert not np.isnan(sa[st_ < 3]).any(), (sa, st_)
        assert (np.asarray(call("count_unstable")) >= -1).all()
    elif kind == "neutral_bound":
        assert not np.isnan(r).any()
    elif kind == "critical_delays":
        assert finite_where(True, r.tau, r.omega)
    elif kind in ("hopf", "hopf_generic"):
        assert finite_where(np.asarray(r.status) == 0, r.tau_c, r.omega_c)
    elif kind == "simulate":
        ok = np.asarray(r.status) == 0
        assert np.isfinite(r.t).all()
        for x in (r.theta, r.dtheta, r.ddtheta, r.torque):
            x = np.moveaxis(np.asarray(x), 0, -1) if np.ndim(r.status) else np.asarray(x)
            assert np.isfinite(x[ok]).all() if np.ndim(r.status) else (
                not ok or np.isfinite(x).all())
    elif kind == "continue_orbits":
        assert np.isfinite(r.p).all() and np.isfinite(r.amplitude).all()
    elif kind == "critical_perturbation":
        ok = np.asarray(r.status) == 0
        assert finite_where(ok, r.critical_size, r.lower, r.upper)
        assert (np.asarray(r.lower)[ok] <= np.asarray(r.critical_size)[ok]).all()


@st.composite
def calls(draw, budget: int = 2):
    label, call, params, kw, fixed = draw(st.sampled_from(TARGETS))
    names = (*params, *kw)
    keys = [k for k in (*params, *kw) if k not in fixed]
    changed = draw(st.lists(st.sampled_from(keys), min_size=1, max_size=budget, unique=True))
    p, k = dict(params), dict(kw)
    for key in changed:
        value = draw(ARBITRARY)
        target = p if key in p else k
        if value is MISSING:
            if target is p:
                del target[key]
        else:
            target[key] = value
    return label, call, p, k, names


KNOWN: tuple = ()
"""Open gaps, to be reported (none now: the generic cubic part at extreme gains, kp =
2.6e12 for the stick, is flagged DEGENERATE, and the ankle-hip spectrum at delays of
1e153 s ``boundary``, as the one-joint engine flags such points)."""


def known(label: str, exc: Exception) -> bool:
    kind = label.rsplit(".", 1)[-1]
    return any(kind in kinds and text in str(exc) for kinds, text in KNOWN)


def run(label, call, p, kw, names) -> None:
    start = time.process_time()
    args = (*names, "model", "form")  # a parameter left out is named too
    try:
        with deadline(BOUND):
            r = call(p, kw)
    except (ValueError, ArithmeticError) as exc:
        if known(label, exc):
            return
        if not isinstance(exc, ValueError):
            raise
        assert "\n" not in str(exc), str(exc)
        assert names_one(exc, args), f"{label}: {exc}"
        return
    assert time.process_time() - start < BOUND
    name = label.split(".")[0]
    again = ((lambda m: getattr(balancecli, m)(**kw)) if name == "balancecli" else
             (lambda m: getattr(balancecli.model(name, **p), m)()))
    if label.rsplit(".", 1)[-1] != "model":
        check_result(label, r, again)


@FAST
@given(calls())
def test_arbitrary_arguments_give_a_result_or_one_line_naming_one(case):
    run(*case)


@pytest.mark.slow
@SLOW
@given(calls())
def test_arbitrary_arguments_at_length(case):
    run(*case)


# -- the critical perturbation of BoundModel is the basin job's ---------------------------

def test_the_critical_perturbation_is_the_basin_maps_and_a_simulation_brackets_it(tmp_path):
    """At a point of a small ``balance basin`` map (tests/jobs/test_basin.py's, 2 x 2) the API
    gives the file's numbers, and direct simulations just below and above the size (the
    bracket) stand and fall."""
    import h5py

    cfg, out = tmp_path / "b.yaml", tmp_path / "b.h5"
    cfg.write_text(BASIN)
    res = CliRunner().invoke(main, ["basin", str(cfg), "-o", str(out), "-j", "1", "--no-plot",
                                    "-q", "--set", "basin.x.num=2", "--set", "basin.y.num=2",
                                    "--set", "basin.steps_per_delay=10"])
    assert res.exit_code == 0, res.output
    with h5py.File(out) as f:
        crit, lower, upper = f["critical_size"][0, 0], f["lower"][0, 0], f["upper"][0, 0]
        flag, tau, A = f["status"][0, 0], f["tau"][0], f["A"][0]
    v = dict(J=60.0, mgl=600.0, k_t=471.0, b_t=0.0, Kp=1200.0, Kd=200.0, alpha=15.0,
             Ka=A * 60.0, tau=tau)
    r = balancecli.model(**v).critical_perturbation("lean", (0.0, 0.15), tol=1e-3,
                                                    horizon=30.0, steps_per_delay=10)
    assert flag == 0 and int(r.status) == 0
    assert (float(r.critical_size), float(r.lower), float(r.upper)) == (crit, lower, upper)
    assert upper - lower <= 1e-3 and lower < crit < upper
    s = balancecli.model(**v).simulate(phi0=np.array([lower, upper]), t_end=30.0,
                                       dt=tau / 10, method="rk4-steps")
    assert s.status.tolist() == [0, 1] and s.fall_time[1] <= 30.0


def test_the_critical_push_of_the_ankle_hip_model_brackets_a_fall():
    """Several joints: the push along (1, -1) just below the size stands, just above it
    falls (the joint simulation of the same model)."""
    m = balancecli.model("ankle-hip", **AH)
    r = m.critical_perturbation("push", (0.0, 1.0), tol=0.02, horizon=5.0)
    assert int(r.status) == basin.OK and float(r.upper) - float(r.lower) <= 0.02
    push = np.array([float(r.lower), float(r.upper)])[:, None] * [1.0, -1.0]
    s = m.simulate(theta0=np.zeros((2, 2)), dtheta0=push, t_end=5.0, dt=0.1 / 20)
    assert s.status.tolist() == [0, 1] and s.theta.shape[1:] == (2, 2)
    assert np.isnan(s.fall_time[0]) and s.fall_time[1] <= 5.0
