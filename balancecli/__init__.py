"""balance: stability and bifurcation analysis of delayed-feedback models of human balance.

Reproduces Insperger, Milton & Stepan (2013, J R Soc Interface 10:20120763) and Zhang,
Stepan & Insperger (2018, J R Soc Interface 20170771). See the README for the CLI and
the notebook API below.
"""

__version__ = "0.1.0"

from .api import (
    continue_orbits,
    count_unstable,
    critical_delays,
    hopf,
    neutral_bound,
    rightmost_root,
    simulate,
    spectral_abscissa,
    status,
)

__all__ = ["continue_orbits", "count_unstable", "critical_delays", "hopf", "neutral_bound",
           "rightmost_root", "simulate", "spectral_abscissa", "status", "__version__"]
