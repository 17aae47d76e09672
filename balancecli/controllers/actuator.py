"""The actuator between a controller and the joints: a tanh saturation per joint, with
passive stiffness and damping.

Joint i receives T_i = -alpha_i tanh(c_i / alpha_i) - [K theta + B theta']_i, c the
controller's torque demand (the delayed feedback of :mod:`.continuous`), alpha_i the
largest torque the muscles of that joint give (inf: a linear actuator), K and B the
passive stiffness and damping matrices of the joints (Zhang, Stepan & Insperger 2018,
eqs. 2.1-2.6, where m = 1: k_t and b_t); :func:`balancecli.numerics.integration.
integrate_joints.torques` computes it.
"""

from __future__ import annotations

from ..parameters import Parameter


class TanhActuator:
    """Saturation alpha_i tanh(c_i / alpha_i) per joint, passive K and B (module doc)."""

    name = "tanh"
    matrices = {
        "K": Parameter("N m rad-1", "passive stiffness matrix", "K_{"),
        "B": Parameter("N m s rad-1", "passive damping matrix", "B_{"),
    }
    defaults = {"K": 0.0, "B": 0.0}

    def limits(self, joints: tuple[str, ...]) -> dict[str, Parameter]:
        """The saturation torques alpha1..alpham, one per joint (named from the ground up)."""
        return {f"alpha{i}": Parameter("N m", f"saturation torque of the {joint}",
                                       rf"$\alpha_{i}$", True)
                for i, joint in enumerate(joints, 1)}
