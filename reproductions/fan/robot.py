"""The robot of Fan et al.'s example, built from the parameters in ``published.toml`` [inputs.robot].

The paper's seven physical parameters (after Liu et al., 2009) are garbled in the
OCR; ``published.toml`` lists the values chosen here and what each is chosen to
match.  The friction factor ``c`` is not an input: it is solved from the yaw
damping ``b`` (:func:`consensus_verify.plants.friction_for_yaw_damping`), and ``b``
is the value the published consensus azimuth 2.3 fixes (``published.toml``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from consensus_verify.plants import (
    DifferentialDriveCoefficients,
    LinearPlant,
    differential_drive_coefficients,
    differential_drive_robot,
    friction_for_yaw_damping,
)

#: The physical parameters read from [inputs.robot] (c is derived from the yaw damping b).
PHYSICAL = ("M", "I_v", "I_w", "r", "l", "k")


@dataclass(frozen=True)
class RobotModel:
    """The plant of the example and where its numbers come from."""

    params: dict[str, float]  # M, I_v, I_w, r, l, k, c
    yaw_damping: float  # b (input); c solved from it
    plant: LinearPlant
    coefficients: DifferentialDriveCoefficients
    disturbance: str

    @property
    def left_null_vector(self) -> np.ndarray:
        """``w = (0, 1, 1/b)``: ``w^T A = 0`` (the conserved ``theta + omega/b``)."""
        return np.array([0.0, 1.0, 1.0 / self.coefficients.b])


def robot_from_inputs(inputs: dict[str, Any]) -> RobotModel:
    """Build the robot from ``ctx.inputs["robot"]`` (ValueError naming a missing parameter)."""
    missing = [k for k in (*PHYSICAL, "yaw_damping_b", "disturbance") if k not in inputs]
    if missing:
        raise ValueError(f"[inputs.robot] lacks {missing}")
    p = {k: float(inputs[k]) for k in PHYSICAL}
    b = float(inputs["yaw_damping_b"])
    c = friction_for_yaw_damping(b, p["M"], p["I_v"], p["I_w"], p["r"], p["l"])
    params = {**p, "c": c}
    disturbance = str(inputs["disturbance"])
    plant = differential_drive_robot(**params, disturbance=disturbance)  # type: ignore[arg-type]
    coeff = differential_drive_coefficients(**params)
    if not np.isclose(coeff.b, b, rtol=1e-12):  # the inversion is exact up to round-off
        raise ValueError(f"yaw damping {coeff.b} != requested b = {b}")
    return RobotModel(params, b, plant, coeff, disturbance)
