"""balance: stability and bifurcation analysis of delayed-feedback models of human balance.

Reproduces Insperger, Milton & Stepan (2013, J R Soc Interface 10:20120763) and Zhang,
Stepan & Insperger (2018, J R Soc Interface 20170771), and serves every model of the
family declared once (:mod:`balancecli.models`). See the README for the CLI and the
notebook API below.

The module paths of 0.6.0 that moved into :mod:`balancecli.reporting`
(``balancecli.report``, ``balancecli.reports``: :data:`MOVED`) still import, as the same
module objects, with a DeprecationWarning naming the new path; they go in the next
release (CHANGELOG.md). Nothing is imported until they are.
"""

from . import controllers, models  # (callable: balancecli.models() lists the model names)
from ._version import __version__
from .api import (
    BoundModel,
    CriticalPerturbation,
    SimulationResult,
    continue_orbits,
    count_unstable,
    critical_delays,
    hopf,
    model,
    neutral_bound,
    rightmost_root,
    simulate,
    spectral_abscissa,
    status,
)
from .models import Model
from .numerics import alias_moved

__all__ = ["BoundModel", "CriticalPerturbation", "Model", "SimulationResult", "continue_orbits",
           "controllers",
           "count_unstable", "critical_delays", "hopf", "model", "models", "neutral_bound",
           "rightmost_root", "simulate", "spectral_abscissa", "status", "__version__"]

MOVED = {"report": "reporting.page", "reports": "reporting.summaries"}
"""The 0.6.0 modules of the top level and where each now lives (below ``balancecli``)."""


alias_moved(__name__, MOVED)
