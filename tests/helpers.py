"""Helpers shared by the tests."""

from __future__ import annotations

import h5py
import numpy as np

VOLATILE_ATTRS = {"history", "created"}
"""Root attributes that record when and how a file was made, not what it holds."""


def h5_contents(path) -> dict:
    """Every dataset (as arrays) and attribute of a file, keyed by path, timestamps aside."""
    out: dict = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            out[f"{name}"] = obj[()]
        for k, v in obj.attrs.items():
            if k in ("DIMENSION_LIST", "REFERENCE_LIST"):
                continue
            out[f"{name}@{k}"] = v

    with h5py.File(path, "r") as fh:
        for k, v in fh.attrs.items():
            if k not in VOLATILE_ATTRS:
                out[f"@{k}"] = v
        fh.visititems(visit)
    return out


def assert_same_h5(a, b) -> None:
    """Two files hold identical data and attributes (bit for bit, NaNs equal)."""
    ca, cb = h5_contents(a), h5_contents(b)
    assert ca.keys() == cb.keys()
    for key in ca:
        va, vb = np.asarray(ca[key]), np.asarray(cb[key])
        assert va.dtype == vb.dtype, key
        assert np.array_equal(va, vb, equal_nan=va.dtype.kind in "fc"), key


# -- the single-link model in the reduced (per J) terms the tests were written in -------

from balancecli import models  # noqa: E402
from balancecli.numerics import analyses  # noqa: E402
from balancecli.numerics.bifurcation import orbits  # noqa: E402
from balancecli.numerics.integration import integrate  # noqa: E402

SINGLE_LINK = models.get("single-link")


def simulate_reduced(*, g, k, b, P, D, A, tau, sat=0.0, **kw):
    """integrate.simulate of the single-link model given per J: g = m g l/J, k = k_t/J,
    b = b_t/J, (P, D, A) = (Kp, Kd, Ka)/J and s = J/alpha (J = 1)."""
    sat = np.asarray(sat, dtype=float)
    with np.errstate(divide="ignore"):
        alpha = np.where(sat == 0, np.inf, 1 / np.where(sat == 0, 1.0, sat))
    v = {"J": 1.0, "mgl": g, "k_t": k, "b_t": b, "Kp": P, "Kd": D, "Ka": A, "tau": tau,
         "alpha": alpha}
    return integrate.simulate(SINGLE_LINK, v, **kw)


def system(values, **override):
    """The orbits.System of the single-link model at physical values."""
    return orbits.system(SINGLE_LINK, {**values, **override})


def hopf_branch(values, **kw):
    return analyses.continue_orbits(SINGLE_LINK, values, **kw)


def hopf_point(**phys):
    """The closed-form Hopf point of the single-link model."""
    return SINGLE_LINK.hopf_closed_form(phys)
