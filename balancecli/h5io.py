"""HDF5 output in the netCDF-4 shape: the only user of h5py. Writes are atomic.

Each axis is a 1-D dataset made a dimension scale and attached to the variables that
use it; every dataset has ``units`` and ``long_name``; per-point status is a CF flag
variable; provenance (title, history, source, references, the config text, the
resolved spec, the tool version) goes in root attributes. A file is written under a
temporary name beside the target and renamed into place only when complete, so the
output path never holds a half-written file.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

REFERENCES = ("Insperger, Milton & Stepan 2013, J R Soc Interface 10:20120763; "
              "Zhang, Stepan & Insperger 2018, J R Soc Interface 20170771")


def provenance() -> dict[str, str]:
    """Attributes every output carries: conventions, references, version, time."""
    import datetime

    from ._version import __version__

    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    return {"Conventions": "CF-1.8", "references": REFERENCES, "balance_version": __version__,
            "created": now}


@contextmanager
def atomic_h5(path: str | os.PathLike) -> Iterator[h5py.File]:
    """Open a new HDF5 file that appears at ``path`` only once the block succeeds."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as fh:
            yield fh
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp made it private; give it the usual mode
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _set_attrs(obj, attrs: Mapping[str, Any]) -> None:
    for key, value in attrs.items():
        if isinstance(value, dict | list | tuple) and not isinstance(value, np.ndarray):
            value = json.dumps(value)
        obj.attrs[key] = value


def write_dimension(fh: h5py.Group, name: str, values: np.ndarray, attrs: Mapping[str, Any]):
    """A coordinate variable: a 1-D dataset made a dimension scale."""
    ds = fh.create_dataset(name, data=np.asarray(values))
    ds.make_scale(name)
    _set_attrs(ds, attrs)
    return ds


def create_variable(fh: h5py.Group, name: str, dims: tuple[str, ...], dtype, attrs,
                    data: np.ndarray | None = None):
    """A variable on named dimensions (already written), with its attributes."""
    shape = tuple(fh[d].shape[0] for d in dims)
    attrs = dict(attrs)
    fill = attrs.pop("_FillValue", None)
    kwargs: dict[str, Any] = {}
    if fill is not None:
        kwargs["fillvalue"] = fill
    if data is None:
        chunks = shape[:-1] and (1,) * (len(shape) - 2) + (min(shape[-2], 64), shape[-1])
        ds = fh.create_dataset(name, shape=shape, dtype=dtype, chunks=chunks or None, **kwargs)
    else:
        ds = fh.create_dataset(name, data=np.asarray(data, dtype=dtype), **kwargs)
    if fill is not None:
        ds.attrs["_FillValue"] = np.array(fill, dtype=ds.dtype)
    for i, d in enumerate(dims):
        ds.dims[i].attach_scale(fh[d])
    _set_attrs(ds, attrs)
    return ds


@dataclass(frozen=True)
class Variable:
    """One variable of an output: its dimensions, data, units and long name (CF), and any
    further attributes (``flag_values``, ``flag_meanings``, ``_FillValue``). A variable
    whose single dimension is its own name is a coordinate (a dimension scale).

    ``data`` None: the variable is created empty (of ``dtype``) and filled from the
    group's blocks, so that a large grid is never held whole.
    """

    dims: tuple[str, ...]
    data: Any
    units: str
    long_name: str
    attrs: Mapping[str, Any] = field(default_factory=dict)
    dtype: Any = None


@dataclass
class Group:
    """The variables of one HDF5 group (coordinates among them) and, optionally, an
    iterator of blocks ``(index, {name: array})`` that fill the variables created empty:
    ``index`` is a tuple of slices or integers into them."""

    variables: dict[str, Variable]
    blocks: Iterable[tuple[tuple, Mapping[str, np.ndarray]]] = ()


def index_dimension(name: str, n: int, long_name: str) -> Variable:
    """A coordinate 0..n-1 for a dimension without physical values."""
    return Variable((name,), np.arange(n, dtype=np.int32), "1", long_name)


def write(path: str | os.PathLike, groups: Mapping[str, Group],
          attrs: Mapping[str, Any]) -> None:
    """Write a job's output atomically: ``groups`` maps a group name ("/" for the root)
    to its :class:`Group`; coordinates are written first and attached to the rest."""
    with atomic_h5(path) as fh:
        _set_attrs(fh, attrs)
        for gname, group in groups.items():
            g = fh.require_group(gname)
            coords = {n: v for n, v in group.variables.items() if v.dims == (n,)}
            for name, var in coords.items():
                write_dimension(g, name, np.asarray(var.data),
                                {"units": var.units, "long_name": var.long_name, **var.attrs})
            created = {}
            for name, var in group.variables.items():
                if name in coords:
                    continue
                a = {"units": var.units, "long_name": var.long_name, **var.attrs}
                if var.data is None:
                    created[name] = create_variable(g, name, var.dims, var.dtype, a)
                    continue
                data = np.asarray(var.data)
                if data.dtype.kind == "U":
                    data = data.astype(h5py.string_dtype())
                create_variable(g, name, var.dims, var.dtype or data.dtype, a, data)
            for index, arrays in group.blocks:
                for name, ds in created.items():
                    ds[index] = arrays[name]


def read(path: str | os.PathLike, group: str = "/"):
    """Every dataset of one group as numpy arrays, its attributes, and the root's."""
    with h5py.File(path, "r") as fh:
        g = fh[group]
        data = {name: g[name][()] for name in g if isinstance(g[name], h5py.Dataset)}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in fh.attrs.items()}
        var_attrs = {name: dict(g[name].attrs) for name in data}
        groups = [name for name in g if isinstance(g[name], h5py.Group)]
    attrs["groups"] = groups
    return data, attrs, var_attrs


def model_of(path: str | os.PathLike) -> str:
    """The model of a result file (files written before the registry: single-link)."""
    with h5py.File(path, "r") as fh:
        model = fh.attrs.get("model", "single-link")
    return model.decode() if isinstance(model, bytes) else str(model)


def job_of(path: str | os.PathLike) -> str:
    """The job that wrote a result file (its ``job`` attribute; files written before it
    existed name the job at the end of ``source``); "" if it is not a balance result."""
    with h5py.File(path, "r") as fh:
        job = fh.attrs.get("job")
        source = str(fh.attrs.get("source", ""))
    if job is not None:  # text, or not ours (another program's attribute of that name)
        return job.decode(errors="replace") if isinstance(job, bytes) else \
            job if isinstance(job, str) else ""
    return source.rsplit(" ", 1)[-1] if source.startswith("balance ") else ""


HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
"""The first bytes of an HDF5 superblock, at offset 0 or, after a user block, at 512,
1024, 2048, ... (the HDF5 file format specification, section 2.1)."""


def is_hdf5(path: str | os.PathLike) -> bool:
    """Whether ``path`` is an HDF5 file by its signature (whatever its name; a damaged
    file that still has its superblock counts); False if it cannot be read."""
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            offset = 0
            while offset + len(HDF5_SIGNATURE) <= size:
                fh.seek(offset)
                if fh.read(len(HDF5_SIGNATURE)) == HDF5_SIGNATURE:
                    return True
                offset = max(512, 2 * offset)
    except OSError:
        return False
    return False


def is_result(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a readable balance result (an HDF5 file naming its job)."""
    try:
        return job_of(path) != ""
    except (OSError, ValueError, TypeError):  # damaged, not HDF5, or an odd attribute
        return False


def fingerprint_of(path: str | os.PathLike) -> str | None:
    """The run fingerprint of a complete result file (None: not a readable result)."""
    try:
        with h5py.File(path, "r") as fh:
            fp = fh.attrs.get("run_fingerprint")
    except OSError:
        return None
    return None if fp is None else fp.decode() if isinstance(fp, bytes) else str(fp)
