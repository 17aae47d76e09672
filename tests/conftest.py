"""Shared fixtures: paths, a CLI runner, small configs written on the fly."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


SMALL_CHART = """\
title: small test chart
form: zhang2018
preset: zhang2018
parameters: {A: 0.4}
chart:
  x: {name: P, start: 0.0, stop: 40.0, num: 31}
  y: {name: D, start: 0.0, stop: 10.0, num: 23}
  dcurves: true
"""


@pytest.fixture
def small_config(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_CHART)
    return path
