"""Position servos of the tail joints and fins: lag and slew limit.

Each servo follows its setpoint, extrapolated at the setpoint's own rate between
updates (the gait node sends position and velocity), through a first-order lag
of time constant tau and a slew-rate limit; its angle is clipped to the range.
The joint acceleration the tail force needs comes from the rate's change over
the step. Angles in rad, rates in rad/s, times in s.

The extrapolation (and the rate fed forward) lasts one servo frame from the
setpoint's arrival, the time until the next one is due: a real position servo
only ever holds the last pulse it was sent, so when setpoints stop coming the
target stops where that frame took it and the servo holds there. It never runs
on to its end stop on the last velocity.

A bank of n servos is one (n, N_COLUMNS) array, columns S_ANGLE.. S_AGE, with
limits (n, N_LIMITS) from :func:`limits`; :func:`servo_step` is compiled, as the
simulator calls it every 1 ms, and :func:`servo_step_into` is the same step in
place, for the batch's allocation-free loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import Servo, SharkParameters
from shark_sim.jit import cached_njit

FloatArray = NDArray[np.float64]

# S_AGE: time since the setpoint arrived, s.
S_ANGLE, S_RATE, S_ACCELERATION, S_TARGET, S_TARGET_RATE, S_AGE = range(6)
N_COLUMNS = 6
# L_FRAME: how long a setpoint's rate is extrapolated, s: one frame at the servo's update rate.
L_ANGLE, L_RATE, L_TAU, L_FRAME = range(4)
N_LIMITS = 4
# The robot's bank: rows of the three tail joints, then the port and starboard fins.
TAIL, FINS = slice(0, 3), slice(3, 5)
N_BANK = 5
# The step allocates nothing, so it runs without numba's reference counting (shark_sim.model.dynamics._kernel);
# numba's stubs do not list the option.
_STEP_OPTIONS: dict[str, Any] = {'nogil': True, '_nrt': False}
_kernel = cached_njit(**_STEP_OPTIONS)


def bank_limits(params: SharkParameters) -> FloatArray:
    """(N_BANK, N_LIMITS) limits of the robot's bank: the tail joint servos, then the fin servos."""
    return np.vstack([limits(params.joint_servo, TAIL.stop - TAIL.start), limits(params.fin_servo,
                                                                                 FINS.stop - FINS.start)])


def limits(servo: Servo, count: int) -> FloatArray:
    """(count, N_LIMITS) limits of ``count`` servos of one kind: angle, rate, time constant, frame."""
    return np.tile([servo.angle_limit, servo.rate_limit, servo.time_constant, 1.0 / servo.update_rate],
                   (count, 1))


def at_rest(count: int) -> FloatArray:
    """``count`` servos at zero, holding zero."""
    return np.zeros((count, N_COLUMNS))


def with_setpoint(bank: FloatArray, rows: slice, position: FloatArray, velocity: FloatArray) -> FloatArray:
    """A copy of ``bank`` whose ``rows`` take a new setpoint: position (rad), rate to extrapolate (rad/s)."""
    out = bank.copy()
    out[rows, S_TARGET] = position
    out[rows, S_TARGET_RATE] = velocity
    out[rows, S_AGE] = 0.0
    return out


@cached_njit(nogil=True)
def servo_step(bank: FloatArray, lim: FloatArray, dt: float) -> FloatArray:
    """Advance every servo by ``dt``; returns the new bank."""
    out = bank.copy()
    servo_step_into(out, lim, dt)
    return out


@cached_njit(nogil=True, inline='always')  # inlined into the kernels' inner loops, as the copies were
def vehicle_inputs_into(bank: FloatArray, kin: FloatArray, fins: FloatArray) -> None:
    """The vehicle's inputs from the robot's bank: the tail joints' angles, rates and accelerations into
    ``kin`` (9,) in that order, the fin angles into ``fins`` (2,). Compiled, for the stepping loops."""
    n_tail = TAIL.stop - TAIL.start
    for j in range(n_tail):
        kin[j] = bank[TAIL.start + j, S_ANGLE]
        kin[n_tail + j] = bank[TAIL.start + j, S_RATE]
        kin[2 * n_tail + j] = bank[TAIL.start + j, S_ACCELERATION]
    for j in range(FINS.stop - FINS.start):
        fins[j] = bank[FINS.start + j, S_ANGLE]


@_kernel
def servo_step_into(bank: FloatArray, lim: FloatArray, dt: float) -> None:
    """:func:`servo_step` in place: each row is read whole before it is written."""
    for i in range(bank.shape[0]):
        # The setpoint's rate counts for the steps that start within its frame (half a step of margin
        # for the sum of the ages' rounding); past it the target holds.
        age = bank[i, S_AGE]
        feed = bank[i, S_TARGET_RATE] if age + 0.5 * dt < lim[i, L_FRAME] else 0.0
        # The error compares angle and target at the same instant; then the target moves on.
        wanted = feed + (bank[i, S_TARGET] - bank[i, S_ANGLE]) / max(lim[i, L_TAU], dt)
        target = bank[i, S_TARGET] + feed * dt
        rate = min(max(wanted, -lim[i, L_RATE]), lim[i, L_RATE])
        angle = bank[i, S_ANGLE] + rate * dt
        if abs(angle) >= lim[i, L_ANGLE]:
            angle = min(max(angle, -lim[i, L_ANGLE]), lim[i, L_ANGLE])
            rate = 0.0
        previous_rate = bank[i, S_RATE]
        bank[i, S_ANGLE] = angle
        bank[i, S_RATE] = rate
        bank[i, S_ACCELERATION] = (rate - previous_rate) / dt
        bank[i, S_TARGET] = target
        bank[i, S_AGE] = age + dt
