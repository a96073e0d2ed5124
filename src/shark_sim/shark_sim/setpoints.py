"""The simulator's checks on its actuator inputs, each refusal naming the field and the limit.

A servo setpoint names its joints in the bank's order and gives a finite position
(rad) within the servo's range for each, with an optional finite rate (rad/s); the
weight's position (m) lies within its travel. A refused input leaves the last valid
one in force.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def servo_setpoint(names: Sequence[str], position: Sequence[float], velocity: Sequence[float],
                   expected: tuple[str, ...], limit: float) -> FloatArray | str:
    """The (2, n) positions and rates of a setpoint for the joints ``expected``, or why it is refused.

    Args:
        names: The joint names the setpoint gives.
        position: One position per joint, rad.
        velocity: One rate per joint, rad/s, or none (the servos then hold still).
        expected: The bank's joint names in order.
        limit: The servos' range, +-rad.

    """
    if list(names) != list(expected):
        return f'names {list(names)}, expected {list(expected)}'
    positions = np.asarray(position, dtype=np.float64)
    rates = np.asarray(velocity, dtype=np.float64) if len(velocity) else np.zeros(len(expected))
    if positions.shape != (len(expected),) or rates.shape != (len(expected),):
        return f'need {len(expected)} positions (and velocities)'
    for name, value in zip(expected + expected, np.concatenate([positions, rates]), strict=True):
        if not math.isfinite(value):
            return f'{name} is {value}'
    for name, value in zip(expected, positions, strict=True):
        if abs(value) > limit + 1e-9:
            return f'{name} position {value:.4f} rad beyond the servo range +-{limit:.4f} rad'
    return np.stack([positions, rates])


def weight_position(position: float, travel: float) -> str | None:
    """Why a movable weight position (m) is refused, or None within +-``travel`` (m)."""
    if not math.isfinite(position) or abs(position) > travel + 1e-9:
        return f'position {position} m outside the travel +-{travel:g} m'
    return None
