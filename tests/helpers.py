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
