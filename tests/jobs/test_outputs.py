"""Every kind of output opens as a labelled dataset (xarray, h5netcdf engine)."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from balancecli.cli import main

from ..conftest import CONFIGS


def small_run(tmp_path_factory, config: str, nx: int, ny: int):
    """A config of configs/ at reduced resolution; the path of its HDF5 file."""
    out = tmp_path_factory.mktemp("o") / "out.h5"
    result = CliRunner().invoke(main, ["chart", str(CONFIGS / config), "-o", str(out), "-q",
                                       "--set", f"chart.x.num={nx}", "--set",
                                       f"chart.y.num={ny}"], prog_name="balance")
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def zoom_chart(tmp_path_factory):
    return small_run(tmp_path_factory, "insperger2013/fig3.yaml", 41, 31)


@pytest.fixture(scope="module")
def panel_chart(tmp_path_factory):
    return small_run(tmp_path_factory, "zhang2018/fig3.yaml", 21, 17)


def test_panel_chart_is_labelled_dataset(panel_chart):
    with xr.open_dataset(panel_chart, engine="h5netcdf") as ds:
        assert ds["spectral_abscissa"].dims == ("panel", "D", "P")
        for name in ("spectral_abscissa", "root_real", "root_imag", "n_unstable", "status"):
            assert ds[name].dims == ("panel", "D", "P")
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs
        assert ds["spectral_abscissa"].attrs["units"] == "s-1"
        assert ds["P"].attrs["units"] == "s-2" and ds["D"].attrs["units"] == "s-1"
        assert list(ds["A"].values) == [-0.2, 0.0, 0.2, 0.4, 0.6, 0.8]
        assert ds["A"].dims == ("panel",)
        assert ds["dcurve_P"].dims == ("panel", "dcurve_point")
        assert ds["status"].attrs["flag_meanings"].split()[0] == "ok"
        np.testing.assert_array_equal(ds["status"].attrs["flag_values"], np.arange(5))
        assert ds.attrs["source"].startswith("balance ")
        assert "references" in ds.attrs and "config" in ds.attrs
        spec = json.loads(ds.attrs["spec"])
        assert spec["x"]["name"] == "P"
        # n_unstable is stored with its fill value; defined points are integers >= 0.
        assert np.nanmin(ds["n_unstable"].values) >= 0


def test_zoom_group_is_labelled_dataset(zoom_chart):
    with h5py.File(zoom_chart) as fh:
        assert "zoom1" in fh
    with xr.open_dataset(zoom_chart, engine="h5netcdf", group="zoom1") as ds:
        assert ds["n_unstable"].dims == ("panel", "kd", "kp")
        assert float(ds["kp"].min()) == 1.8 and float(ds["kp"].max()) == 2.4
    with xr.open_dataset(zoom_chart, engine="h5netcdf") as ds:
        assert ds["spectral_abscissa"].attrs["units"] == "1"
        assert ds["dcurve_real_kp"].values[0] == 2.0


def test_physical_units(tmp_path):
    out = tmp_path / "f4.h5"
    result = CliRunner().invoke(main, ["chart", str(CONFIGS / "insperger2013" / "fig4.yaml"),
                                       "-o", str(out), "--set", "chart.x.num=11",
                                       "--set", "chart.y.num=9", "--no-plot", "-q"],
                                prog_name="balance")
    assert result.exit_code == 0, result.output
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["Kp"].attrs["units"] == "N m rad-1"
        assert ds["taylor_Kd"].dims == ("panel", "taylor_vertex")
        assert np.isnan(ds["taylor_Kp"].values[1]).all()  # no Taylor boundary for PDA
        assert np.isfinite(ds["taylor_Kp"].values[0]).all()
