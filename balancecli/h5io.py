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
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

REFERENCES = ("Insperger, Milton & Stepan 2013, J R Soc Interface 10:20120763; "
              "Zhang, Stepan & Insperger 2018, J R Soc Interface 20170771")


def provenance() -> dict[str, str]:
    """Attributes every output carries: conventions, references, version, time."""
    import datetime

    from . import __version__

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


def write_chart(path: str | os.PathLike, groups, attrs: Mapping[str, Any]) -> None:
    """Write a chart file, streaming each grid from its blocks.

    ``groups`` is a list of ``(name, layout, extra, blocks)``: the group ("/" for the
    root), its :func:`balancecli.chart.layout`, further variables ``{name: (dims, data,
    attrs)}`` (D-curves) and an iterator of ``(panel, row_start, row_stop, arrays)``, so
    no more than one task's results are held at once.
    """
    with atomic_h5(path) as fh:
        _set_attrs(fh, attrs)
        for name, layout, extra, blocks in groups:
            _write_grid(fh.require_group(name), layout, extra, blocks)


def _write_grid(g: h5py.Group, layout, extra, blocks) -> None:
    for name, values in layout["dims"].items():
        write_dimension(g, name, values, layout["coord_attrs"][name])
    extra_dims = {d for dims, _, _ in extra.values() for d in dims} - set(layout["dims"])
    for d in sorted(extra_dims):
        n = next(data.shape[dims.index(d)] for dims, data, _ in extra.values() if d in dims)
        write_dimension(g, d, np.arange(n, dtype=np.int32),
                        {"long_name": f"index along {d.replace('_', ' ')}", "units": "1"})
    for name, (dims, dtype, a, data) in layout["panel_variables"].items():
        create_variable(g, name, dims, dtype, a, data)
    grid = {name: create_variable(g, name, dims, dtype, a)
            for name, (dims, dtype, a) in layout["variables"].items()}
    for name, (dims, data, a) in extra.items():
        create_variable(g, name, dims, np.asarray(data).dtype, a, data)
    for panel, r0, r1, arrays in blocks:
        for name, ds in grid.items():
            ds[panel, r0:r1, :] = arrays[name]


def write_tables(path: str | os.PathLike, groups: Mapping[str, tuple[Mapping, Mapping]],
                 attrs: Mapping[str, Any]) -> None:
    """Write small results atomically: ``groups`` maps a group name ("/" for the root)
    to ``(dims, variables)``, dims ``{name: (values, attrs)}`` (coordinate variables)
    and variables ``{name: (dim names, data, attrs)}``."""
    with atomic_h5(path) as fh:
        _set_attrs(fh, attrs)
        for gname, (dims, variables) in groups.items():
            g = fh.require_group(gname)
            for name, (values, a) in dims.items():
                write_dimension(g, name, np.asarray(values), a)
            for name, (vdims, data, a) in variables.items():
                data = np.asarray(data)
                if data.dtype.kind == "U":
                    data = data.astype(h5py.string_dtype())
                create_variable(g, name, vdims, data.dtype, a, data)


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
