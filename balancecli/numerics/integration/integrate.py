"""Time histories of any model of the family, vectorised over trajectories.

The equation (:mod:`balancecli.models.base`; for the single-link model Zhang, Stepan &
Insperger 2018, eq. 2.6 and Insperger, Milton & Stepan 2013, eqs. 3.1-3.5):

    phi'' = f(phi, phi', u(c)),    c = P phi_tau + D phi'_tau + A phi''_tau,

with f the model's right-hand side (``model.rhs``; its linearisation with
``geometric=False``) and the actuator u(c) = tanh(s c)/s (s = model.saturation; s = 0:
linear). With a dead zone (2013) each term of c is switched off while its delayed
signal is below its threshold. The model turns u into its physical control output.

Two methods:

* ``rk4`` (default): the step divides the delay, tau = N h. Then the stage times of
  step n lie exactly one delay after those of step n - N, and the delayed state and
  *its derivative* (the neutral term phi''(t - tau)) are that step's stored stage
  values. This is RK4 applied to the smooth system of the method of steps, so it keeps
  order 4 and honours the breakpoints t = k tau: the jump of phi'' at t = 0 propagates
  to every multiple of tau and never smooths out. With a dead zone the right-hand
  side switches inside steps and the order drops to one (measured in the tests); the
  switching is sharp in the model itself.
* ``semi-discretisation``: the zeroth-order semi-discretisation of Insperger & Stepan
  (2011), as the 2013 paper used for its fig. 6: over each step the delayed terms and
  the geometric remainder g (G(phi) - phi) are frozen and the linear part
  phi'' + b phi' - a phi is solved exactly (matrix exponential). First order.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..feedback import control as pda
from ..flags import SimulationStatus, meanings
from .tableau import DENOMINATOR, NODES, WEIGHTS

# The status flags (defined in flags.py; these names are kept).
OK = SimulationStatus.OK
FELL = SimulationStatus.FELL
NONFINITE = SimulationStatus.NONFINITE
FLAG_MEANINGS = meanings(SimulationStatus)
METHODS = ("rk4", "semi-discretisation", "rk4-steps")
INTERVAL_BATCH = 16
"""Batches up to this size run rk4 by whole delay intervals (fastest for few
trajectories); larger ones step by step, where numpy's per-call cost is shared."""
"""rk4: by delay interval (fast); rk4-steps: the same scheme step by step (reference)."""


class Simulation(NamedTuple):
    """Samples (n_out, *batch) of t [s], phi [rad], phi' [rad/s], phi'' [rad/s^2] and
    the control torque per J [1/s^2] (times J: N m); ``fall_time`` [s] (NaN if none)
    and ``status`` per trajectory."""

    t: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    torque: np.ndarray
    fall_time: np.ndarray
    status: np.ndarray


def simulate(model, values, *, t_end, phi0, dphi0=0.0, geometric=True,
             deadzone=None, fall_angle=np.inf, steps_per_delay: int = 50, every: int = 1,
             method: str = "rk4", history=None, pulse=None, settle=0.0) -> Simulation:
    """Integrate ``model`` at parameters ``values`` from the history phi(t) = phi0 +
    dphi0 t on [-tau, 0] to ``t_end``.

    ``history``: optional callable t -> (phi, phi', phi'') at times t < 0 (arrays of the
    batch shape) replacing that line, while the state at t = 0 stays (phi0, dphi0)
    (e.g. a push: upright history, dphi0 = v0). ``pulse`` = (f, duration): an external
    angular acceleration f [rad/s^2] (broadcast), added on 0 <= t < duration [s]; in the step
    that contains the pulse's end it acts with the fraction of the step it covers, so
    the impulse f duration is exact. Both run the step-by-step loop.

    All parameters broadcast to the batch shape; each trajectory has its own step
    h = tau / steps_per_delay. ``deadzone`` = (phi_s, dphi_s, ddphi_s) thresholds
    [rad, rad/s, rad/s^2] or None. Samples every ``every``-th step; phi'' and the
    torque are the limits from the right at each sample. A trajectory stops (its
    samples are NaN from then on) when |phi| > fall_angle or the solution is no longer
    finite.

    ``settle`` (per trajectory, 0: off) also stops a trajectory, as not fallen (status
    OK), once |phi| and tau |phi'| have stayed below it for a whole delay: where the
    upright is linearly stable and no dead zone acts, a state that small can no longer
    fall (the model is linear there to ~settle^2), so its fall verdict is final. For the
    fall-risk maps, which need only that verdict; with a dead zone it is ignored.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)} (got {method!r})")
    lin = model.linear(values)
    _, b, P, D, A, tau, phi0, dphi0, sat, fall, settle = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (*lin, phi0, dphi0, model.saturation(values),
                                                fall_angle, settle)))
    v = {k: np.broadcast_to(np.asarray(x, dtype=float), phi0.shape) for k, x in values.items()}
    N = int(steps_per_delay)
    h = tau / N
    n_steps = int(np.ceil(np.max(np.asarray(t_end) / h)))
    thresholds = None if deadzone is None else [np.asarray(x, dtype=float) for x in deadzone]
    settle = np.zeros_like(settle) if thresholds is not None else settle
    control = pda.law(P, D, A, sat, thresholds)
    rhs = model.rhs(v, geometric)

    def line(t):
        """phi, phi', phi'' of the initial function at t <= 0."""
        return phi0 + dphi0 * t, dphi0, np.zeros_like(phi0)

    given = history
    history = line if given is None else given
    if pulse is not None:
        f_pulse, pulse_end = (np.broadcast_to(np.asarray(x, dtype=float), phi0.shape)
                              for x in pulse)
    if method.startswith("rk4") and given in (None, upright) and \
            getattr(model, "dynamics", None) is not None and \
            (thresholds is None or all(np.ndim(x) == 0 for x in thresholds)):
        line_ = np.zeros(phi0.shape + (2,)) if given is upright else np.stack([phi0, dphi0], -1)
        pulse_ = (np.zeros(phi0.shape + (2,)) if pulse is None
                  else np.stack([f_pulse, pulse_end], -1))
        compiled = _simulate_compiled(model, v, geometric, thresholds, N, t_end, phi0, dphi0,
                                      line_, pulse_, fall, every, (P, D, A, tau, sat),
                                      settle)
        if compiled is not None:
            return compiled
    if method == "rk4" and phi0.size <= INTERVAL_BATCH and given is None and pulse is None \
            and not settle.any():
        return _simulate_by_interval(model, v, t_end, phi0, dphi0, geometric, deadzone, fall, N,
                                     every)
    step = (rk4_step if method.startswith("rk4")
            else _sd_stepper(model.linear(v), model.remainder(v, geometric), h))
    shape = phi0.shape
    ring = np.empty((3, N, 4) + shape)  # stage values of the last N steps: phi, phi', phi''
    n_out = n_steps // every + 1
    out = np.full((4, n_out) + shape, np.nan)
    out_t = np.empty((n_out,) + shape)
    phi, dphi = phi0.copy(), dphi0.copy()
    alive = np.ones(shape, dtype=bool)
    settling = bool(settle.any())
    quiet = np.zeros(shape, dtype=np.int64)  # steps in a row below ``settle``
    status = np.full(shape, OK, dtype=np.int8)
    fall_time = np.full(shape, np.nan)
    # Overflow is data here (status NONFINITE), not an error to warn about.
    with np.errstate(over="ignore", invalid="ignore"):
        for n in range(n_steps + 1):
            t = n * h
            slot = n % N
            if n < N:
                delayed = [history(t + c * h - tau) for c in NODES]
            else:
                delayed = [(ring[0, slot, i], ring[1, slot, i], ring[2, slot, i]) for i in range(4)]
            u0 = control(*delayed[0])  # before the ring slot (its views) is overwritten
            force, on = rhs, np.zeros(shape)
            if pulse is not None and n * np.min(h) < np.max(pulse_end):
                on = f_pulse * np.clip((pulse_end - t) / h, 0.0, 1.0)

                def force(x, dx, u, on=on):
                    return rhs(x, dx, u) + on
            new_phi, new_dphi, stages = step(phi, dphi, h, delayed, control, force, on)
            for i, (sp, sd, sa) in enumerate(stages):
                ring[0, slot, i], ring[1, slot, i], ring[2, slot, i] = sp, sd, sa
            if n % every == 0:
                j = n // every
                out_t[j] = t
                out[:, j] = np.where(alive, [phi, dphi, stages[0][2], u0], np.nan)
            if n == n_steps:
                break
            bad = alive & ~(np.isfinite(new_phi) & np.isfinite(new_dphi))
            fell = alive & ~bad & (np.abs(new_phi) > fall)
            status[bad], status[fell] = NONFINITE, FELL
            fall_time = np.where(fell, t + h, np.where(bad, t, fall_time))
            alive &= ~(bad | fell)
            phi = np.where(alive | fell, new_phi, phi)
            dphi = np.where(alive | fell, new_dphi, dphi)
            if settling:
                small = (np.abs(new_phi) < settle) & (np.abs(new_dphi) * tau < settle)
                quiet = np.where(small, quiet + 1, 0)
                alive &= quiet <= N
            if not alive.any():
                out = out[:, : n // every + 1]
                out_t = out_t[: n // every + 1]
                break
    return Simulation(out_t, out[0], out[1], out[2], out[3], fall_time, status)


DENSE_STEPS = 40
"""Up to this many steps per delay an interval is solved as one dense matrix product."""
FIXED_POINT_TOL = 1e-12
"""Relative change of the geometric remainder at which the interval iteration stops."""


def upright(t):
    """The upright history (phi = phi' = phi'' = 0 before t = 0), e.g. before a push:
    ``simulate(..., history=upright)`` (the compiled kernel knows it by name)."""
    return 0.0, 0.0, 0.0


def _simulate_compiled(model, v, geometric, thresholds, N, t_end, phi0, dphi0, line, pulse,
                       fall, every, gains, settle) -> Simulation | None:
    """:func:`simulate` (rk4) by the compiled kernel, the same scheme and stopping; None
    where numba or the model's dynamics cannot run it. ``gains`` = (P, D, A, tau, s), all
    arrays of the batch shape."""
    from ..engines import kernels

    shape = phi0.shape

    def flat(x):  # a writeable, contiguous copy per trajectory
        return np.array(np.broadcast_to(np.asarray(x, dtype=float), shape)).ravel()
    prm = np.stack([flat(x) for x in model.dynamics_parameters(v, geometric)], axis=1)
    dz = None if thresholds is None else [float(x) for x in thresholds]
    P, D, A, tau, s = (flat(x) for x in gains)
    res = kernels.rk4(model.dynamics, prm, P, D, A, tau, s, dz, N, t_end,
                      flat(phi0), flat(dphi0), np.array(line).reshape(-1, 2),
                      np.array(pulse).reshape(-1, 2), flat(fall), every, flat(settle))
    if res is None:
        return None
    t, out, fall_time, status = res
    n_out = out.shape[1]
    phi, dphi, ddphi, u = (out[i].reshape((n_out,) + shape) for i in range(4))
    return Simulation(t.reshape((n_out,) + shape), phi, dphi, ddphi, u,
                      fall_time.reshape(shape), status.reshape(shape))


def rk4_step(phi, dphi, h, delayed, control, rhs, _on=0.0):
    """One RK4 step (:mod:`.tableau`) of phi'' = rhs(phi, phi', control(delayed)) with
    the delayed terms at the stage times (stage-aligned): ``delayed[i]`` the delayed
    signals of stage i, ``control`` maps them to the control argument of ``rhs``. Arrays
    of the batch shape (and for several joints, joints last; ``h`` then broadcasts
    against them). Returns the new phi, phi' and the stages' (phi, phi', phi'')."""
    stages = []
    sum_v = np.zeros_like(phi)
    sum_a = np.zeros_like(phi)
    kv = ka = sum_v
    for i, c in enumerate(NODES):
        sp = phi + c * h * kv if i else phi
        sd = dphi + c * h * ka if i else dphi
        kv, ka = sd, rhs(sp, sd, control(*delayed[i]))
        stages.append((sp, sd, ka))
        sum_v += WEIGHTS[i] * kv
        sum_a += WEIGHTS[i] * ka
    return phi + h / DENOMINATOR * sum_v, dphi + h / DENOMINATOR * sum_a, stages


def _sd_stepper(lin, remainder, h):
    """The zeroth-order semi-discretisation step (Insperger & Stepan 2011, ch. 3).

    x = (phi, phi'): x' = M x + (0, f), M = [[0, 1], [a, -b]], f = r - u frozen over the
    step (r the model's nonlinear remainder); x_{n+1} = Phi x_n + Gamma f_n, Phi = e^{M h},
    Gamma = int_0^h e^{M s} ds (0, 1)^T, from one matrix exponential of the augmented 3x3
    matrix per trajectory.
    """
    from scipy.linalg import expm

    a, b = np.broadcast_arrays(lin.a, lin.b)
    shape = np.shape(a)
    Phi = np.empty(shape + (2, 2))
    Gam = np.empty(shape + (2,))
    for idx in np.ndindex(shape):
        Maug = np.zeros((3, 3))
        Maug[0, 1] = 1.0
        Maug[1, 0], Maug[1, 1], Maug[1, 2] = a[idx], -b[idx], 1.0
        E = expm(Maug * h[idx])
        Phi[idx], Gam[idx] = E[:2, :2], E[:2, 2]

    def step(phi, dphi, _h, delayed, control, _force, on=0.0):
        u = control(*delayed[0])
        f = remainder(phi, dphi, u) + on - u
        acc = a * phi - b * dphi + f
        new_phi = Phi[..., 0, 0] * phi + Phi[..., 0, 1] * dphi + Gam[..., 0] * f
        new_dphi = Phi[..., 1, 0] * phi + Phi[..., 1, 1] * dphi + Gam[..., 1] * f
        stage = (phi, dphi, acc)
        return new_phi, new_dphi, [stage] * 4

    return step


def _simulate_by_interval(model, v, t_end, phi0, dphi0, geometric, deadzone, fall, N,
                          every) -> Simulation:
    """:func:`simulate` for method rk4, through :func:`rk4_by_interval`."""
    shape = phi0.shape
    with np.errstate(over="ignore", invalid="ignore"):  # blow-ups are reported as status
        phi, dphi, ddphi, u, fell_at, status = rk4_by_interval(
            model, v, t_end=t_end, phi0=phi0, dphi0=dphi0, geometric=geometric,
            deadzone=deadzone, fall_angle=fall, steps_per_delay=N)
    h = np.ravel(np.broadcast_to(model.linear(v).tau, shape)) / N
    last = phi.shape[0] - 1 if (fell_at < 0).any() else min(int(fell_at.max()),
                                                             phi.shape[0] - 1)
    rows = np.arange(0, last + 1, every)
    t = rows[:, None] * h[None, :]
    fall_time = np.where(fell_at >= 0, fell_at * h, np.nan)
    if (status == NONFINITE).any():
        fall_time = np.where(status == NONFINITE, (fell_at - 1) * h, fall_time)
    t_ = t.reshape((rows.size,) + shape)
    phi_, dphi_, ddphi_, u_ = (x[rows].reshape((rows.size,) + shape)
                               for x in (phi, dphi, ddphi, u))
    return Simulation(t_, phi_, dphi_, ddphi_, u_, fall_time.reshape(shape),
                      status.reshape(shape))


def rk4_by_interval(model, values, *, t_end, phi0, dphi0=0.0, geometric=True, deadzone=None,
                    fall_angle=np.inf, steps_per_delay: int = 50, max_iterations: int = 50):
    """The RK4 method of steps of :func:`simulate`, one delay interval at a time.

    Within an interval the delayed terms are known, so u at every stage is known and
    RK4 for x = (phi, phi'), x' = M x + (0, r - u), M = [[0, 1], [a, -b]], r the
    model's nonlinear remainder (``model.remainder``), is the linear recurrence
    x_{n+1} = R x_n + sum_i G_i f_i in the stage forcings f_i = r(Y_i) - u_i. It is
    solved for all N steps at once in the eigenbasis of R (cumulative sums), and the
    small nonlinear remainder r by fixed-point iteration over the interval; the fixed
    point is the step-by-step RK4 solution (to about 1e-12). A trajectory that passes
    ``fall_angle`` or stops being finite is frozen from that step on. Returns flat
    arrays: phi, phi', phi'', u (the control per J at stage 1) at every step, shape
    (n_steps + 1, batch), and per trajectory the index of the fall step (-1 if none)
    and a status flag.
    """
    a, b, P, D, A, tau, phi0, dphi0, sat, fall = (
        np.ravel(x).astype(float) for x in np.broadcast_arrays(
            *model.linear(values), phi0, dphi0, model.saturation(values), fall_angle))
    B = phi0.size
    N = int(steps_per_delay)
    h = tau / N
    n_steps = int(np.ceil(np.max(t_end / h)))
    stage_values = {k: np.ravel(np.broadcast_to(np.asarray(x, dtype=float), (B,)))[:, None, None]
                    for k, x in values.items()}
    remainder = model.remainder(stage_values, geometric)
    th = None if deadzone is None else [float(x) for x in deadzone]
    control = pda.law(P[:, None, None], D[:, None, None], A[:, None, None],
                      sat[:, None, None], th)

    # Affine maps of one RK4 step: stage states Y_i = S_i x + sum_j T_ij f_j and
    # x' = R x + sum_i G_i f_i, found by applying the stage formulas to unit inputs.
    M = np.zeros((B, 2, 2))
    M[:, 0, 1], M[:, 1, 0], M[:, 1, 1] = 1.0, a, -b
    e = np.array([0.0, 1.0])

    def one_step(x, f):  # x (B, 2, m), f (B, 4, m) -> Y (B, 4, 2, m), x_next (B, 2, m)
        Ys: list[np.ndarray] = []
        Ks: list[np.ndarray] = []
        hh = h[:, None, None]
        for i, c in enumerate(NODES):
            Y = x if i == 0 else x + c * hh * Ks[-1]
            K = np.einsum("bij,bjm->bim", M, Y) + e[None, :, None] * f[:, i][:, None, :]
            Ys.append(Y)
            Ks.append(K)
        total = WEIGHTS[0] * Ks[0]  # from the first slope on: K0 + 2 K1 + 2 K2 + K3
        for w, K in zip(WEIGHTS[1:], Ks[1:]):
            total = total + w * K
        return np.stack(Ys, axis=1), x + hh / DENOMINATOR * total

    zero_f = np.zeros((B, 4, 2))
    S, R = one_step(np.broadcast_to(np.eye(2), (B, 2, 2)).copy(), zero_f)
    unit = np.zeros((B, 4, 4))
    unit[:, np.arange(4), np.arange(4)] = 1.0
    T, G = one_step(np.zeros((B, 2, 4)), unit)  # T (B, 4 stages, 2, 4 inputs), G (B, 2, 4)
    mu, V = np.linalg.eig(R)
    Vinv = np.linalg.inv(V)

    n_int = -(-n_steps // N)
    phi = np.full((n_int * N + 1, B), np.nan)
    dphi = np.full_like(phi, np.nan)
    ddphi = np.full_like(phi, np.nan)
    torque = np.full_like(phi, np.nan)
    fell_at = np.full(B, -1)
    status = np.full(B, OK, dtype=np.int8)
    alive = np.ones(B, dtype=bool)
    x0 = np.stack([phi0, dphi0], axis=1)
    prev = None  # stage values (phi, phi', phi'') of the previous interval, (B, N, 4)
    j = np.arange(N)
    powers = mu[:, None, :] ** (j[None, :, None] + 1)  # mu^(n+1), (B, N, 2)
    # Batched matrix forms (matmul is much cheaper than einsum for these small shapes).
    Gt = G.transpose(0, 2, 1)  # (B, 4, 2): c = f @ Gt
    Vt, Vinvt = V.transpose(0, 2, 1), Vinv.transpose(0, 2, 1)
    St = S.reshape(B, 8, 2).transpose(0, 2, 1)  # (B, 2, 8): Y = x @ St + f @ Tt
    Tt = T.reshape(B, 8, 4).transpose(0, 2, 1)  # (B, 4, 8)

    def solve_interval(f, x0):
        c = np.matmul(f, Gt)
        d = np.matmul(c, Vinvt)
        z0 = np.matmul(x0[:, None, :], Vinvt)  # (B, 1, 2)
        zs = powers * (z0 + np.cumsum(d / powers, axis=1))
        xs = np.matmul(zs, Vt).real  # x_{n+1}
        x_start = np.concatenate([x0[:, None, :], xs[:, :-1]], axis=1)
        Y = (np.matmul(x_start, St) + np.matmul(f, Tt)).reshape(B, N, 4, 2)
        return xs, x_start, Y

    if N <= DENSE_STEPS:
        # Few steps per delay: the whole interval map (stage forcings, start state) ->
        # (states, stage states) is one small matrix per trajectory, built once from unit
        # inputs, so each fixed-point iteration is a single matrix-vector product.
        K = 4 * N + 2
        eye = np.eye(K)
        fu = np.broadcast_to(eye[:, :4 * N].reshape(1, K, N, 4), (B, K, N, 4))
        xu = np.broadcast_to(eye[:, 4 * N:].reshape(1, K, 2), (B, K, 2))
        c = np.matmul(fu, Gt[:, None])
        d = np.matmul(c, Vinvt[:, None])
        z0 = np.matmul(xu[:, :, None, :], Vinvt[:, None])
        pw = powers[:, None]
        xs_u = np.matmul(pw * (z0 + np.cumsum(d / pw, axis=2)), Vt[:, None]).real
        xst_u = np.concatenate([xu[:, :, None, :], xs_u[:, :, :-1]], axis=2)
        Y_u = np.matmul(xst_u, St[:, None]) + np.matmul(fu, Tt[:, None])
        maps = np.concatenate([xs_u.reshape(B, K, -1), xst_u.reshape(B, K, -1),
                               Y_u.reshape(B, K, -1)], axis=2).transpose(0, 2, 1)

        def solve_interval(f, x0):  # noqa: F811 - the same map, as one product
            inp = np.concatenate([f.reshape(B, 4 * N), x0], axis=1)[..., None]
            out = np.matmul(maps, inp)[..., 0]
            return (out[:, :2 * N].reshape(B, N, 2), out[:, 2 * N:4 * N].reshape(B, N, 2),
                    out[:, 4 * N:].reshape(B, N, 4, 2))

    r_guess = np.zeros((B, N, 4))
    fall_min = fall.min()
    for m in range(n_int):
        if prev is None:
            ts = ((j[:, None] + np.array(NODES)[None, :]) * h[:, None, None]
                  - tau[:, None, None])
            u = control(phi0[:, None, None] + dphi0[:, None, None] * ts,
                        dphi0[:, None, None] + 0 * ts, 0 * ts)
        else:
            u = control(*prev)
        r = r_guess
        xs, x_start, Y = solve_interval(r - u, x0)
        if geometric:
            # Each trajectory iterates until its own remainder settles and is then held,
            # so a trajectory in a batch gets exactly what it gets alone.
            todo = np.ones(B, dtype=bool)
            for _ in range(max_iterations):
                r_new = remainder(Y[..., 0], Y[..., 1], u)
                change = np.abs(r_new - r).max(axis=(1, 2))
                settled = ~(change > FIXED_POINT_TOL * (1 + np.abs(r_new).max(axis=(1, 2))))
                r = r_new if todo.all() else np.where(todo[:, None, None], r_new, r)
                xs, x_start, Y = solve_interval(r - u, x0)
                todo &= ~settled
                if not todo.any():
                    break
        f = r - u
        r_guess = r
        acc_stage = a[:, None, None] * Y[..., 0] - b[:, None, None] * Y[..., 1] + f
        sl = slice(m * N, (m + 1) * N)
        phi[sl], dphi[sl], ddphi[sl] = x_start[..., 0].T, x_start[..., 1].T, acc_stage[..., 0].T
        torque[sl] = u[:, :, 0].T
        # Falls and blow-ups: freeze the trajectory (zero state, zero control) after them.
        # (A cheap global test first: most intervals have neither.)
        if not (np.isfinite(xs).all() and np.abs(xs[:, :, 0]).max() <= fall_min):
            bad = ~np.isfinite(xs).all(axis=(1, 2))
            over = np.abs(xs[:, :, 0]) > fall[:, None]
            stop = alive & (bad | over.any(axis=1))
            first = np.where(bad, np.argmax(~np.isfinite(xs[:, :, 0]), axis=1),
                             np.argmax(over, axis=1))
            fell_at[stop] = m * N + first[stop] + 1
            status[stop & bad] = NONFINITE
            status[stop & ~bad] = FELL
            alive &= ~stop
            if not alive.any():
                break
        x0 = xs[:, -1]
        prev = (Y[..., 0], Y[..., 1], acc_stage)
        if not alive.all():
            dead = ~alive[:, None, None]
            x0 = np.where(alive[:, None], x0, 0.0)
            prev = (np.where(dead, 0.0, prev[0]), np.where(dead, 0.0, prev[1]),
                    np.where(dead, 0.0, prev[2]))
            r_guess = np.where(dead, 0.0, r_guess)
    if alive.any():
        end = n_int * N  # the first sample of an interval not run: its state, and its
        phi[end], dphi[end] = x0[:, 0], x0[:, 1]  # control from the last interval's stages
        if prev is not None:
            u_end = control(*prev)[:, :1, :1]
            p_end, d_end = x0[:, None, None, 0], x0[:, None, None, 1]
            r_end = remainder(p_end, d_end, u_end) if geometric else 0.0 * u_end
            ddphi[end] = (a[:, None, None] * p_end - b[:, None, None] * d_end + r_end
                          - u_end)[:, 0, 0]
            torque[end] = u_end[:, 0, 0]
    n = n_steps + 1
    late = fell_at > n_steps  # past t_end, inside the last interval: not within the run
    fell_at[late], status[late] = -1, OK
    for i in np.nonzero(fell_at >= 0)[0]:
        for arr in (phi, dphi, ddphi, torque):
            arr[fell_at[i]:, i] = np.nan  # as the step-by-step loop: NaN from that sample
    return phi[:n], dphi[:n], ddphi[:n], torque[:n], fell_at, status
