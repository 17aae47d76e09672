"""The tolerances of the certified root engines (:mod:`.roots`, :mod:`.matrix_roots`)
and of their compiled kernels, defined once in a module of their own: the kernels read
them without importing the engines that load the kernels."""

NEUTRAL_TOL = 1e-12
"""|ka| within this of 1 is treated as the degenerate case |A| = 1."""

CHAIN_MARGIN = 0.1
"""Counting lines stay this far (in s) right of the neutral chain ln|ka|, where the
argument principle needs ever longer stretches of line (see :func:`line_length`)."""

CERTIFY_GAP = 0.25
"""The certifying line runs this far (in s) left of the rightmost root found."""

NEWTON_TOL = 1e-13
NEWTON_MAXITER = 60
RESIDUAL_TOL = 1e-10
"""A converged root has |D(s)| below this times the size of the terms of D."""

NO_ROOT_LINE = -5.0
"""Certifying line where Newton found no root right of an absent (ka = 0) chain."""

LINE_CLEARANCE = 0.02
"""No found root may lie closer than this (in Re s) to a certifying line."""

BOUNDARY_TOL = 1e-10
"""A rightmost root with |Re s| below this (relative) lies on the stability boundary."""

LENGTH_QUANTUM = 32
"""Sample counts are rounded up to a multiple of this, so that points can share grids."""

MAX_LINE_SAMPLES = 1 << 22
"""A counting line needing more samples than this (a point within about 1e-6 of
|A| = 1, where the line length grows as 1/(1 - |A|)) is not sampled: the count is
ambiguous and the point flagged (boundary or methods disagree) rather than a memory
error or an hour's sampling."""

SEED_LINE = 0.5
"""A second line (besides the imaginary axis) whose minima of |det Delta| seed Newton:
the quartic has more roots near the axis than the single-link quadratic, and roots
right of the axis are found from it."""
