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
    setpoint = np.zeros((2, count))
    setpoint[0] = position
    if len(velocity):
        setpoint[1] = velocity
    # Checked whole, as arrays: a setpoint arrives every servo frame, and the usual one passes.
    if not np.isfinite(setpoint).all():
        row, column = np.argwhere(~np.isfinite(setpoint))[0]
        return f'{expected[column]} is {setpoint[row, column]}'
    beyond = np.abs(setpoint[0]) > limit + 1e-9
    if beyond.any():
        column = int(np.argmax(beyond))  # the first beyond the range
        return f'{expected[column]} position {setpoint[0, column]:.4f} rad beyond the servo range +-{limit:.4f} rad'
    return setpoint


def weight_position(position: float, travel: float) -> str | None:
    """Why a movable weight position (m) is refused, or None within +-``travel`` (m)."""
    if not math.isfinite(position) or abs(position) > travel + 1e-9:
        return f'position {position} m outside the travel +-{travel:g} m'
    return None
