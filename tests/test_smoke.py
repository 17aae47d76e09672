"""Every config under configs/ runs end to end at reduced resolution, and plots."""

from __future__ import annotations

import pytest
import xarray as xr
from click.testing import CliRunner

from balancecli.cli import main

from .conftest import CONFIGS

ALL_CONFIGS = sorted(CONFIGS.rglob("*.yaml"))


def test_there_is_a_config_per_reproduced_chart():
    names = {str(p.relative_to(CONFIGS)) for p in ALL_CONFIGS}
    for fig in ("zhang2018/fig3.yaml", "insperger2013/fig3.yaml", "insperger2013/fig4.yaml",
                "insperger2013/fig5.yaml", "insperger2013/fig7.yaml", "insperger2013/fig8.yaml"):
        assert fig in names


@pytest.mark.parametrize("config", ALL_CONFIGS, ids=lambda p: str(p.relative_to(CONFIGS)))
def test_config_smoke(config, tmp_path):
    out = tmp_path / "out.h5"
    result = CliRunner().invoke(main, ["chart", str(config), "-o", str(out), "-q", "-j", "1",
                                       "--set", "chart.x.num=25", "--set", "chart.y.num=19"],
                                prog_name="balance")
    assert result.exit_code == 0, result.output
    assert out.with_suffix(".png").stat().st_size > 5000
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert (ds["status"].values != 2).mean() > 0.99  # methods agree almost everywhere
