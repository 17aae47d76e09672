"""The classical fourth-order Runge-Kutta tableau, the one every integrator here steps with.

For x' = F(t, x) a step of size h evaluates four slopes k_i: stage i at t + NODES[i] h,
from x + NODES[i] h k_(i-1) (the classical tableau's only nonzero a_ij is
a_(i,i-1) = c_i), and then

    x_(n+1) = x_n + h / DENOMINATOR * sum_i WEIGHTS[i] k_i.

The weights are the integers over their common denominator 6, as the integrators always
wrote them (1/6 and 1/3 would round differently). Read by the numpy stepper
(:func:`balancecli.numerics.integration.integrate.rk4_step`, for one joint and for several), the
delay-interval solver (:func:`.integrate.rk4_by_interval`) and the compiled kernel
(:mod:`.kernels`, which freezes these plain tuples as constants).
"""

from __future__ import annotations

NODES = (0.0, 0.5, 0.5, 1.0)
"""c_i: the stage times as fractions of the step."""

WEIGHTS = (1.0, 2.0, 2.0, 1.0)
"""b_i times DENOMINATOR."""

DENOMINATOR = 6.0
