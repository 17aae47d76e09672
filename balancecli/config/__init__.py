"""Configs: YAML -> frozen, typed specs, with errors that name the key path.

:mod:`.fields` reads the YAML, applies ``--set`` overrides and holds the field checks
and the chart spec; :mod:`.analysis` the specs of tau-crit, hopf, simulate and basin.
"""

from .analysis import (
    BasinSpec,
    HopfSpec,
    JointSimulateSpec,
    SimulateSpec,
    TauCritSpec,
    basin_spec,
    hopf_spec,
    load,
    simulate_spec,
    tau_crit_spec,
)
from .fields import (
    Axis,
    ChartSpec,
    ConfigError,
    apply_overrides,
    chart_spec,
    default_output,
    load_chart,
    read_yaml,
    runner_section,
)

__all__ = ["Axis", "BasinSpec", "ChartSpec", "ConfigError", "HopfSpec", "JointSimulateSpec",
           "SimulateSpec",
           "TauCritSpec", "apply_overrides", "basin_spec", "chart_spec", "default_output",
           "hopf_spec", "load", "load_chart", "read_yaml", "runner_section",
           "simulate_spec", "tau_crit_spec"]
