"""The compiled kernels (balancecli.numerics.engines.kernels) against the numpy path they replace.

The simulation kernel runs the same stage-aligned RK4 on the method of steps, one trajectory at a
time; the numpy path runs it vectorised over the batch (or by whole delay intervals for
small batches, iterated to 1e-12). The chart kernel runs the certified rightmost-root
engine point by point; the numpy path runs it in lockstep over blocks of points.
Verdicts must be identical and numbers equal to 1e-9 relative (issue 14); a model whose
dynamics numba cannot compile, or a machine without numba, gets the numpy path and one
note.
"""

from __future__ import annotations

import numpy as np
import pytest

from balancecli import models
from balancecli.config import load_chart
from balancecli.jobs import chart
from balancecli.models.base import Model
from balancecli.numerics.engines import kernels
from balancecli.numerics.integration import integrate
from balancecli.numerics.spectrum import generator, roots

from ..conftest import CONFIGS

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


# -- the chart engine ---------------------------------------------------------------

CHARTS = ["zhang2018/fig3", "insperger2013/fig3", "insperger2013/fig4", "insperger2013/fig5",
          "insperger2013/fig7", "insperger2013/fig8", "stick/chart-kp-kd", "stick/chart-l-tau"]


def both_engines(*coeffs):
    """The compiled and the numpy :func:`roots.rightmost` at the same points."""
    compiled = roots.rightmost(*coeffs)
    with kernels.numpy_path():
        reference = roots.rightmost(*coeffs)
    return compiled, reference


def assert_same_spectrum(compiled, reference, coeffs, flagged_share=1e-3):
    """Verdicts identical; roots and abscissae equal to 1e-9 relative (issue 14).

    The one exception: inside a cluster of roots at the imaginary axis (fig. 8's corner
    P = D = alpha, a near-triple root at s = 0) Newton is chaotic, and rounding decides
    whether an engine settles a count or flags the point (boundary, methods disagree).
    There a settled count must equal the generator's (n = 96), and such points stay
    below ``flagged_share`` of the chart."""
    settled = (compiled.status == roots.OK) & (reference.status == roots.OK)
    np.testing.assert_array_equal(compiled.n_unstable[settled], reference.n_unstable[settled])
    flagged = np.nonzero(compiled.status != reference.status)[0]
    assert flagged.size <= flagged_share * compiled.status.size
    for i in flagged:
        lam = np.linalg.eigvals(generator.generator_matrix(*(c[i] for c in coeffs), n=96))
        for sp in (compiled, reference):
            if sp.status[i] == roots.OK:
                assert sp.n_unstable[i] == np.sum(lam[np.abs(lam) < 48].real > 0)
    same = compiled.status == reference.status
    np.testing.assert_array_equal(compiled.n_unstable[same], reference.n_unstable[same])
    np.testing.assert_array_equal(np.isnan(compiled.root[same]), np.isnan(reference.root[same]))
    np.testing.assert_allclose(compiled.root[same], reference.root[same], rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(compiled.spectral_abscissa[same],
                               reference.spectral_abscissa[same], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", CHARTS)
def test_the_compiled_chart_engine_gives_the_numpy_engines_charts(name):
    """Every chart of both papers and of the stick, every panel and view on a 21 x 21 grid
    (41 x 41 in the slow suite): the same status, unstable count and rightmost root."""
    chart_points_agree(name, 21)


@pytest.mark.slow
@pytest.mark.parametrize("name", CHARTS)
def test_the_compiled_chart_engine_gives_the_numpy_engines_charts_finer(name):
    chart_points_agree(name, 41)


def chart_points_agree(name, num):
    _, spec = load_chart(CONFIGS / f"{name}.yaml", [f"chart.x.num={num}", f"chart.y.num={num}"])
    parts = [chart.scaled_grid(spec, k, view=v) for v in range(len(spec.views()))
             for k in spec.view_panels(v)]
    coeffs = [np.concatenate([getattr(q, f).ravel() for q in parts])
              for f in ("alpha", "beta", "p", "d", "ka")]
    compiled, reference = both_engines(*coeffs)
    assert_same_spectrum(compiled, reference, coeffs)
    assert (reference.status == roots.OK).mean() > 0.9


def test_the_compiled_chart_engine_on_hard_points():
    """Random points over wide ranges, and the special ones: |A| = 1 and |A| > 1, no
    neutral term, a root placed on the imaginary axis, points next to the neutral chain
    (fine sample grids beyond the kernel's cos/sin table) and with long counting lines
    (beyond its work array)."""
    rng = np.random.default_rng(14)
    n = 3000
    a, b = rng.uniform(-5, 40, n), rng.uniform(-1, 2, n)
    p, d = rng.uniform(-10, 80, n), rng.uniform(-10, 30, n)
    ka = rng.uniform(-0.99, 0.99, n)
    ka[:200] = 0.0
    ka[200:210] = [1, -1, 1.5, -2, 1 + 1e-13, 0.998, -0.995, 0.999, 0.999, -0.9995]
    a[207:210], b[207:210], p[207:210], d[207:210] = 0.05, 0.01, 0.1, 0.02
    # a root at s = i w: D(i w) = 0 fixes p and d for the given alpha, beta, ka
    w = rng.uniform(0.5, 4, 100)
    s = 1j * w
    rest = -(s * s + b[300:400] * s - a[300:400]) * np.exp(s) - ka[300:400] * s * s
    p[300:400], d[300:400] = rest.real, rest.imag / w
    a[400:405] = 1e7  # counting lines of 32 000 samples, far beyond the work array
    compiled, reference = both_engines(a, b, p, d, ka)
    assert_same_spectrum(compiled, reference, (a, b, p, d, ka), flagged_share=0)
    counts = np.bincount(reference.status, minlength=5)
    assert counts[roots.BOUNDARY] >= 90 and counts[roots.NEUTRAL_UNSTABLE] >= 2
    assert counts[roots.NEUTRAL_DEGENERATE] >= 3


def test_the_one_joint_kernel_is_the_matrix_kernel_on_one_joint():
    """The one-joint engine's functions of D (closed form, real arithmetic on the real
    axis, the samples of a line in a loop without branches: a fast path) against the
    matrix engine's on the same equation as the coefficient array of m = 1 (det Delta of
    1 x 1 matrices), to 1e-12 of the terms' scale: D and D' at complex and real points,
    the residual's scale, and D and F along lines (in the table and beyond it)."""
    import numba

    from balancecli.numerics.engines import certify_kernel as K
    from balancecli.numerics.engines import matrix_kernel as MK
    from balancecli.numerics.engines import rightmost_kernel as RK
    from balancecli.numerics.spectrum import matrix_roots as mr

    @numba.njit
    def at(s, eq):
        return K.characteristic(s, eq) + (K.terms(s + 0j, eq),)

    rng = np.random.default_rng(16)
    cos_tab, sin_tab = kernels._tables()
    for _ in range(40):
        a, b, p, d = rng.uniform(-5, 40), rng.uniform(-1, 2), rng.uniform(-10, 80), \
            rng.uniform(-10, 30)
        ka = rng.uniform(-0.95, 0.95)
        one = RK.OneJoint(a, b, p, d, ka)
        C = np.stack(mr.det_coefficients(*(np.full((1, 1, 1), x) for x in one)), axis=1)[0]
        C = np.ascontiguousarray(C, dtype=float)
        assert np.array_equal(C, [[-a, b, 1.0], [p, d, ka]])
        general = MK.Joints(C)
        for s in [complex(x, y) for x, y in rng.uniform(-3, 6, (20, 2))] + \
                list(rng.uniform(-3, 6, 10)):
            fast, ref = at(s, one), at(s, general)
            assert type(fast[0]) is type(ref[0])  # a real s stays real on both routes
            np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12 * ref[2])
        for sigma, h, level, j1 in ((0.0, 0.1, 0, 400), (1.3, 0.025, 2, 900),
                                    (-0.02, 0.1 / 2**9, 9, 300)):  # level 9: not tabled
            rows = []
            for eq in (one, general):
                work = np.zeros((4, j1 + 1))
                K.line_samples(sigma, eq, h, level, 0, j1, cos_tab, sin_tab, work)
                rows.append(work)
            for fast_row, ref_row in zip(*rows):  # re D, im D, re F, im F
                np.testing.assert_allclose(fast_row, ref_row, rtol=0,
                                           atol=1e-12 * np.abs(ref_row).max())


def test_the_kernel_cache_follows_the_reference_constants(tmp_path):
    """numba checks only a kernel's own file for changes and freezes the constants it
    takes from tolerances.py: the cache folder is named after the sources, so a changed
    tolerance compiles afresh instead of running stale code."""
    import shutil
    from pathlib import Path

    before = kernels._constants_tag()
    for name in kernels.TAGGED_SOURCES:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        shutil.copy(Path(kernels.__file__).parents[1] / f"{name}.py", tmp_path / f"{name}.py")
    assert kernels._constants_tag(tmp_path) == before
    source = tmp_path / "tolerances.py"
    source.write_text(source.read_text().replace("NEUTRAL_TOL = 1e-12", "NEUTRAL_TOL = 0.5"))
    assert kernels._constants_tag(tmp_path) != before
    assert kernels._numba().config.CACHE_DIR.endswith(before)


# -- the two-joint engine ---------------------------------------------------------------

def both_matrix_engines(*mats):
    """The compiled and the numpy :func:`matrix_roots.rightmost` at the same points."""
    from balancecli.numerics.spectrum import matrix_roots

    compiled = matrix_roots.rightmost(*mats)
    with kernels.numpy_path():
        reference = matrix_roots.rightmost(*mats)
    return compiled, reference


def assert_same_matrix_spectrum(compiled, reference):
    """Verdicts identical, roots and abscissae equal to 1e-9 relative."""
    np.testing.assert_array_equal(compiled.status, reference.status)
    np.testing.assert_array_equal(compiled.n_unstable, reference.n_unstable)
    np.testing.assert_array_equal(np.isnan(compiled.root), np.isnan(reference.root))
    np.testing.assert_allclose(compiled.root, reference.root, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(compiled.spectral_abscissa, reference.spectral_abscissa,
                               rtol=1e-9, atol=1e-12)


def test_the_compiled_two_joint_engine_gives_the_numpy_engines_chart():
    """Both panels of configs/anklehip/chart-ankle.yaml on a 41 x 41 grid."""
    _, spec = load_chart(CONFIGS / "anklehip" / "chart-ankle.yaml",
                         ["chart.x.num=41", "chart.y.num=41"])
    parts = [chart.scaled_grid(spec, k) for k in range(len(spec.panels))]
    mats = [np.concatenate([np.reshape(getattr(q, f), (-1, 2, 2)) for q in parts])
            for f in ("alpha", "beta", "p", "d", "ka")]
    compiled, reference = both_matrix_engines(*mats)
    assert_same_matrix_spectrum(compiled, reference)
    assert len(set(reference.n_unstable)) >= 3


def test_the_compiled_two_joint_engine_on_hard_points():
    """Random full matrices with passive terms over wide ranges, short delays (many roots
    near the delay-free ones; some points need the generator round, which the numpy path
    takes for the kernel), neutral radii near and beyond 1, rank-one and zero ka."""
    from balancecli.models import ankle_hip as ah
    from balancecli.numerics.spectrum import matrix_roots as mr

    model = models.get("ankle-hip")
    rng = np.random.default_rng(15)
    n = 1500
    body = ah.winter()
    G0, M0 = ah.gravity_stiffness(body), ah.mass_matrix(0.0, body)
    def scatter(lo, hi, size):  # a modal gain times a random matrix near 1
        return rng.uniform(lo, hi, n)[:, None, None] * (1 + size * rng.normal(size=(n, 2, 2)))
    v = {**body, "tau": rng.uniform(0.01, 0.3, n), "Kp": scatter(0.8, 3, 0.3) * G0,
         "Kd": scatter(0, 15, 0.3) * M0, "Ka": scatter(-0.9, 0.9, 0.2) * M0,
         "K": np.abs(rng.normal(size=(n, 2, 2))) * 50, "B": np.abs(rng.normal(size=(n, 2, 2)))}
    v["Ka"][:100] = 0.0
    v["Ka"][100:200] = np.array([[20.0, 0.0], [0.0, 0.0]]) * rng.uniform(0, 1.2, 100)[:, None,
                                                                                      None]
    sc = model.scaled(model.resolve(v))
    compiled, reference = both_matrix_engines(*sc[:5])
    assert_same_matrix_spectrum(compiled, reference)
    counts = np.bincount(reference.status, minlength=5)
    assert counts[roots.OK] > 0.7 * n and counts[roots.NEUTRAL_UNSTABLE] > 0
    live = reference.status == roots.OK
    mats = [np.reshape(x, (-1, 2, 2))[live] for x in sc[:5]]
    dense = kernels.matrix_rightmost(mr.det_coefficients(*mats), np.linalg.eigvals(mats[4]),
                                     mr._delay_free_seeds(*mats), 3)[4]
    assert 0 < dense.sum() < 0.05 * live.sum()  # the generator round was taken
