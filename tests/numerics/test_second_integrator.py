"""RK4 method of steps against an independent integrator: SciPy's DOP853 (adaptive,
error-controlled, order 8) applied interval by interval of the method of steps.

On [m tau, (m+1) tau] the delayed state is the dense output of the previous interval and
the delayed acceleration is the right-hand side evaluated on it, recursively down to the
initial history, so the breakpoints at multiples of tau, where phi'' jumps, are interval
ends for both integrators and neither smooths them.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ..helpers import simulate_reduced

SAT = dict(g=10.0, k=471 / 60, b=0.0, P=20.0, D=200 / 60, A=0.6, tau=0.2, sat=4.0)


def dop853_method_of_steps(g, k, b, P, D, A, tau, sat, phi0, t_end):
    """phi(t_end) of the saturated model from the constant history phi0."""
    pieces = []  # dense outputs of y = (phi, phi') on each delay interval

    def accel(m, s):
        """phi'' at time m tau + s (0 < s <= tau) from the stored intervals."""
        if m < 0:
            return 0.0
        phi, dphi = pieces[m](s)
        return rhs(m, s, phi, dphi)

    def rhs(m, s, phi, dphi):
        if m == 0:
            c = P * phi0
        else:
            pp, dp = pieces[m - 1](s)
            c = P * pp + D * dp + A * accel(m - 1, s)
        return -b * dphi - k * phi + g * np.sin(phi) - np.tanh(sat * c) / sat

    y = np.array([phi0, 0.0])
    n = int(round(t_end / tau))
    for m in range(n):
        sol = solve_ivp(lambda s, u, m=m: [u[1], rhs(m, s, u[0], u[1])], (0.0, tau), y,
                        method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True)
        pieces.append(sol.sol)
        y = sol.y[:, -1]
    return y[0]


def test_rk4_agrees_with_dop853_to_1e9():
    """phi(5 s) of the saturated model (sin, tanh) from a lean of 0.05 rad."""
    ref = dop853_method_of_steps(**SAT, phi0=0.05, t_end=5.0)
    ours = simulate_reduced(**SAT, t_end=5.0, phi0=0.05, steps_per_delay=400).phi[-1]
    assert abs(ours - ref) < 1e-9, (ours, ref)


@pytest.mark.slow
def test_rk4_agrees_with_jitcdde(tmp_path, monkeypatch):
    """JiTCDDE (Ansmann 2018; adaptive Bogacki-Shampine with Hermite interpolation of
    the past, neutral term through dy) at tight tolerances, as docs/models.md section 5
    asks: phi(5 s)."""
    jitcdde = pytest.importorskip("jitcdde")
    monkeypatch.chdir(tmp_path)  # its C build runs setuptools in the working directory
    from symengine import sin, tanh

    y, dy, t = jitcdde.y, jitcdde.dy, jitcdde.t
    g, k, b, P, D, A, tau, sat = (SAT[x] for x in ("g", "k", "b", "P", "D", "A", "tau", "sat"))
    c = P * y(0, t - tau) + D * y(1, t - tau) + A * dy(1, t - tau)
    f = [y(1), -b * y(1) - k * y(0) + g * sin(y(0)) - tanh(sat * c) / sat]
    solver = jitcdde.jitcdde(f, delays=[tau], max_delay=tau, verbose=False)
    solver.constant_past([0.05, 0.0], time=0.0)
    solver.compile_C(simplify=False, do_cse=False, verbose=False)
    solver.set_integration_parameters(atol=1e-12, rtol=1e-12, first_step=1e-8,
                                      max_step=0.01, min_step=1e-14)
    ref = solver.integrate(5.0)[0]
    ours = simulate_reduced(**SAT, t_end=5.0, phi0=0.05, steps_per_delay=400).phi[-1]
    assert abs(ours - ref) < 1e-9, (ours, ref)
