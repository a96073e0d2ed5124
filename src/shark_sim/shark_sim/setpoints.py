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
    count = len(expected)
    if len(position) != count or len(velocity) not in (0, count):
        return f'need {count} positions (and velocities)'
    # Checked number by number as Python floats: a setpoint arrives every servo frame, and numpy's
    # reductions over three numbers (isfinite, all, any) cost the robot's process more than the check.
    # (A message's sequences arrive as numpy arrays or array.array: tolist gives Python floats at once.)
    rows = [np.asarray(position, dtype=np.float64).tolist(),
            np.asarray(velocity, dtype=np.float64).tolist() if len(velocity) else [0.0] * count]
    for row in rows:
        for column, value in enumerate(row):
            if not math.isfinite(value):
                return f'{expected[column]} is {value}'
    for column, value in enumerate(rows[0]):
        if abs(value) > limit + 1e-9:
            return f'{expected[column]} position {value:.4f} rad beyond the servo range +-{limit:.4f} rad'
    return np.array(rows)


def weight_position(position: float, travel: float) -> str | None:
    """Why a movable weight position (m) is refused, or None within +-``travel`` (m)."""
    if not math.isfinite(position) or abs(position) > travel + 1e-9:
        return f'position {position} m outside the travel +-{travel:g} m'
    return None
