"""The parameters of bodies, controllers and actuators: their schema and matrix values.

A parameter is declared once with its units, long name and LaTeX label
(:class:`Parameter`); a matrix parameter (a gain matrix of a controller, the passive
stiffness of an actuator) is given whole -- an m x m nested list, a diagonal of m numbers
or a scalar times the identity (:func:`matrix`) -- and stored by its entries
``Kp[i,j]`` (row, column, from 1: :func:`entry`), which are also the names of chart axes
and sweeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Parameter:
    """Units and description of one named parameter."""

    units: str
    long_name: str
    latex: str
    positive: bool = False




def matrix(x, m: int = 2) -> np.ndarray:
    """A gain given as an m x m nested list, m numbers (its diagonal) or a scalar (times
    the identity), as an array (..., m, m)."""
    forms = (f"an {m} x {m} matrix [[{', '.join(['..'] * m)}], ...], a diagonal of {m} "
             f"numbers [{', '.join(['..'] * m)}] or a number")
    if np.iscomplexobj(x):  # numpy would drop the imaginary part with a warning only
        raise ValueError(f"must be real: {forms} (got a complex array)")
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"must be {forms} (got {' '.join(repr(x).split())})") from None
    if x.ndim == 0:
        return x * np.eye(m)
    if x.shape == (m,):
        return np.diag(x)
    if x.shape[-2:] != (m, m):
        raise ValueError(f"must be {forms} (got shape {x.shape})")
    return x


def entries(m: int) -> tuple[tuple[int, int], ...]:
    """(row, column) of the entries of an m x m matrix, from 1, row by row."""
    return tuple((i, j) for i in range(1, m + 1) for j in range(1, m + 1))


def entry(name: str, i: int, j: int) -> str:
    """The parameter name of entry (i, j) of matrix ``name``: ``Kp[1,2]``."""
    return f"{name}[{i},{j}]"


def matrix_of(v, name: str, m: int = 2) -> np.ndarray:
    """Matrix parameter ``name`` of ``v`` (..., m, m): given whole (:func:`matrix`) or
    by its entries (missing entries 0; arrays broadcast)."""
    if name in v:
        return matrix(v[name], m)
    e = np.broadcast_arrays(*(np.asarray(v.get(entry(name, i, j), 0.0), dtype=float)
                              for i, j in entries(m)))
    return np.stack(e, -1).reshape(e[0].shape + (m, m))
