"""The compiled kernels (balancecli.numerics.kernels) against the numpy path they replace.

The kernel runs the same stage-aligned RK4 on the method of steps, one trajectory at a
time; the numpy path runs it vectorised over the batch (or by whole delay intervals for
small batches, iterated to 1e-12). Verdicts must be identical and numbers equal to
1e-9 relative (issue 14); a model whose dynamics numba cannot compile, or a machine
without numba, gets the numpy path and one note.
"""

from __future__ import annotations

import numpy as np
import pytest

from balancecli import models
from balancecli.models.base import Model
from balancecli.numerics import integrate, kernels

pytest.importorskip("numba")

SL, STICK = models.get("single-link"), models.get("stick")
M = dict(J=60.0, mgl=600.0, k_t=471.0, b_t=4.0, Kp=1200.0, Kd=200.0, Ka=36.0, alpha=15.0,
         tau=0.21)


CASES = [
    ("falls and recovers, interval path", SL, {**M, "b_t": 0.0},
     dict(t_end=20.0, phi0=np.array([0.015, 0.06]), fall_angle=0.5, steps_per_delay=50,
          every=3)),
    ("a batch, step path", SL, M,
     dict(t_end=5.0, phi0=np.linspace(0.0, 0.05, 40), steps_per_delay=20, method="rk4-steps")),
    ("linearised body", SL, M,
     dict(t_end=5.0, phi0=np.array([0.01, 0.02]), geometric=False, steps_per_delay=20)),
    ("dead zone (2013 fig. 6)", SL, {**M, "Ka": 10.0},
     dict(t_end=10.0, phi0=np.array([0.001]), deadzone=(0.004, 0.004, 0.004),
          steps_per_delay=50)),
    ("the stick, one falls", STICK, dict(l=0.32, kp=10.2, kd=2.5, ka=0.1493, tau=0.23,
                                         u_max=10.0),
     dict(t_end=10.0, phi0=np.array([0.2, 0.45]), fall_angle=1.0, steps_per_delay=50)),
    ("initial velocity, linear actuator", SL, {**M, "alpha": np.inf},
     dict(t_end=3.0, phi0=np.array([0.0, 0.01]), dphi0=np.array([0.05, -0.02]),
          steps_per_delay=20)),
    ("gains per trajectory", SL, {**M, "Kp": np.array([1100.0, 1200.0, 1300.0])},
     dict(t_end=4.0, phi0=0.02, steps_per_delay=30, method="rk4-steps")),
    ("a push from upright (basin)", SL, {**M, "b_t": 0.0},
     dict(t_end=20.0, phi0=np.zeros(3), dphi0=np.array([0.02, 0.1, 0.4]),
          history=integrate.upright, fall_angle=0.5, steps_per_delay=20,
          method="rk4-steps")),
    ("a torque pulse (basin)", SL, {**M, "b_t": 0.0},
     dict(t_end=20.0, phi0=np.zeros(3), pulse=(np.array([5.0, 20.0, 60.0]), 0.0105),
          fall_angle=0.5, steps_per_delay=40, method="rk4-steps")),
    ("the stick pushed", STICK, dict(l=0.5, kp=15.0, kd=3.0, ka=0.15, tau=0.15, u_max=10.0),
     dict(t_end=10.0, phi0=np.zeros(2), dphi0=np.array([0.5, 3.0]), history=integrate.upright,
          fall_angle=1.0, steps_per_delay=20, method="rk4-steps")),
]


@pytest.mark.parametrize("name, model, values, kw", CASES, ids=[c[0] for c in CASES])
def test_kernel_equals_the_numpy_path(name, model, values, kw):
    fast = integrate.simulate(model, values, **kw)
    with kernels.numpy_path():
        ref = integrate.simulate(model, values, **kw)
    assert fast.status.tolist() == ref.status.tolist()
    assert np.array_equal(np.isnan(fast.fall_time), np.isnan(ref.fall_time))
    assert np.allclose(fast.fall_time, ref.fall_time, rtol=0, atol=1e-12, equal_nan=True)
    for a, b in zip(fast[:5], ref[:5]):
        assert a.shape == b.shape
        assert np.array_equal(np.isnan(a), np.isnan(b))
        scale = np.nanmax(np.abs(b)) or 1.0
        assert np.nanmax(np.abs(a - b)) <= 1e-9 * scale, name


def test_rhs_is_the_declared_dynamics():
    """rhs(v) is dynamics with its parameters bound: the numpy and the compiled route run
    one declaration of the model."""
    phi, dphi, u = np.linspace(-0.3, 0.3, 7), np.linspace(-1, 1, 7), np.linspace(-2, 2, 7)
    for model, v in ((SL, M), (STICK, dict(l=0.5, kp=1.0, kd=1.0, ka=0.1, tau=0.2))):
        for geometric in (True, False):
            f = model.rhs(v, geometric)(phi, dphi, u)
            g = model.dynamics(phi, dphi, u, model.dynamics_parameters(v, geometric))
            assert np.array_equal(f, g)
    g = M["mgl"] / M["J"]
    k, b = M["k_t"] / M["J"], M["b_t"] / M["J"]
    assert np.allclose(SL.rhs(M)(phi, dphi, u), g * np.sin(phi) - k * phi - b * dphi - u,
                       rtol=0, atol=1e-15)
    assert np.allclose(SL.rhs(M, False)(phi, dphi, u), g * phi - k * phi - b * dphi - u,
                       rtol=0, atol=1e-15)


class Opaque(Model):
    """A model whose dynamics numba cannot compile (it calls a Python object)."""

    name = "opaque"

    class _Gravity:
        def __call__(self, x):
            return np.sin(x)

    gravity = _Gravity()

    @staticmethod
    def dynamics(phi, dphi, u, p):
        return p[0] * Opaque.gravity(phi) - u

    def dynamics_parameters(self, v, geometric=True):
        return (np.asarray(v["a"], dtype=float),)

    def linear(self, v):
        from balancecli.models.base import Linear

        return Linear(v["a"], 0.0, v["P"], v["D"], 0.0, v["tau"])

    def saturation(self, v):
        return 0.0


def test_a_model_that_does_not_compile_gets_the_numpy_path_and_one_note(recwarn):
    v = dict(a=2.0, P=6.0, D=2.0, tau=0.2)
    kernels._STATE.pop("the model's dynamics do not compile (TypingError)", None)
    a = integrate.simulate(Opaque(), v, t_end=2.0, phi0=0.01, steps_per_delay=20)
    b = integrate.simulate(Opaque(), v, t_end=2.0, phi0=0.01, steps_per_delay=20)
    notes = [str(w.message) for w in recwarn if issubclass(w.category, kernels.KernelNote)]
    assert len(notes) == 1 and "do not compile" in notes[0] and "numpy path" in notes[0]
    assert np.array_equal(a.phi, b.phi) and a.status == 0


def test_the_compiled_code_is_cached_outside_the_package():
    """cache=True writes beside the module unless told otherwise: the kernels go to the
    user's cache folder (shared by worker processes), even when numba was imported
    before balance set it."""
    import os
    from pathlib import Path

    import numba

    integrate.simulate(SL, M, t_end=0.5, phi0=0.01)
    package = Path(kernels.__file__).resolve().parents[1]
    where = numba.config.CACHE_DIR or os.environ.get("NUMBA_CACHE_DIR", "")
    assert where and package not in Path(where).resolve().parents
    assert not list(package.rglob("*.nbi"))
