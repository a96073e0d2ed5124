"""The simulator's input checks name the field and the limit."""

from __future__ import annotations

import math

import numpy as np

from shark_sim.setpoints import servo_setpoint, weight_position

NAMES = ('a', 'b')


def test_a_valid_setpoint_gives_positions_and_rates() -> None:
    command = servo_setpoint(['a', 'b'], [0.1, -0.2], [1.0, 2.0], NAMES, 0.5)
    assert isinstance(command, np.ndarray)
    np.testing.assert_array_equal(command, [[0.1, -0.2], [1.0, 2.0]])
    still = servo_setpoint(['a', 'b'], [0.1, -0.2], [], NAMES, 0.5)
    assert isinstance(still, np.ndarray)
    np.testing.assert_array_equal(still[1], [0.0, 0.0])  # no rates: the servos hold still


def test_refusals_name_the_field_and_the_limit() -> None:
    assert servo_setpoint(['b', 'a'], [0.0, 0.0], [], NAMES, 0.5) == "names ['b', 'a'], expected ['a', 'b']"
    assert servo_setpoint(['a', 'b'], [0.0], [], NAMES, 0.5) == 'need 2 positions (and velocities)'
    assert servo_setpoint(['a', 'b'], [0.0, 0.0], [0.0, math.nan], NAMES, 0.5) == 'b is nan'
    assert servo_setpoint(['a', 'b'], [0.0, 0.6], [], NAMES, 0.5) == \
        'b position 0.6000 rad beyond the servo range +-0.5000 rad'
    assert weight_position(0.04, 0.04) is None
    assert weight_position(0.05, 0.04) == 'position 0.05 m outside the travel +-0.04 m'
    assert weight_position(math.inf, 0.04) == 'position inf m outside the travel +-0.04 m'
