"""The sinusoidal gait law (model notes section 6), vectorized over vehicles.

Each joint follows alpha_i(t) = alpha_0 + A_i sin(Phi(t) + phi_i), where the phase
Phi integrates 2 pi f dt so a frequency change never jumps the tail, and the offset
alpha_0 ramps toward its command at a bounded rate. The servo's angle and slew
limits are applied last, so the setpoints are what a servo can follow.

Arrays, all SI (Hz, rad, rad/s, rad/s^2):
    state   (N, 5): phase Phi, offset alpha_0, the three limited setpoints.
    command (N, 3): frequency f, commanded offset, enable (1.0 on, 0.0 off).
    law     (12,):  A_1..A_3, cos phi_1..cos phi_3, sin phi_1..sin phi_3, offset
                    ramp rate, servo angle limit, servo rate limit; build it with
                    :func:`law_vector`.
    kin     (N, 9): joint angles, rates and accelerations, the input of the tail
                    force in shark_sim.

Disabled, the amplitudes drop out and the tail holds the offset.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from shark_description.parameters import Gait, Servo

FloatArray = NDArray[np.float64]

S_PHASE = 0
S_OFFSET = 1
S_SETPOINT = 2
N_GAIT_STATE = 5

C_FREQUENCY = 0
C_OFFSET = 1
C_ENABLE = 2
N_GAIT_COMMAND = 3

L_AMPLITUDE = 0
# Each joint's phase as a unit phasor (cos phi_i, sin phi_i): sin(Phi + phi_i) then takes one sincos of Phi
# a step, not one per joint.
L_PHASE_COS = 3
L_PHASE_SIN = 6
L_RAMP = 9
L_ANGLE_LIMIT = 10
L_RATE_LIMIT = 11
N_LAW = 12

N_KIN = 3 * 3  # joint angles, rates, accelerations of the three joints

_TWO_PI = 2.0 * math.pi
# Cached to disk; releases the GIL; numpy semantics for division by zero (no exception in the hot loop).
_jit = njit(cache=True, nogil=True, error_model='numpy')
# The batch's step: no allocation, so no reference counting (see shark_sim.model.dynamics._kernel).
_STEP_OPTIONS: dict[str, Any] = {'cache': True, 'nogil': True, 'error_model': 'numpy', '_nrt': False}
_kernel = njit(**_STEP_OPTIONS)


def law_vector(gait: Gait, servo: Servo) -> FloatArray:
    """Pack the gait law and the joint servo's limits into the (12,) law vector."""
    return np.array([*gait.amplitudes, *(math.cos(phase) for phase in gait.phases),
                     *(math.sin(phase) for phase in gait.phases), gait.offset_ramp_rate, servo.angle_limit,
                     servo.rate_limit], dtype=np.float64)


@_jit
def gait_update(state: FloatArray, command: FloatArray, law: FloatArray,
                dt: float) -> tuple[FloatArray, FloatArray]:
    """Advance one vehicle's gait by ``dt`` (s > 0).

    Returns the new state (5,) and the joint kinematics at the new time (9,).
    """
    new_state = state.copy()
    kin = np.empty(N_KIN)
    gait_update_into(new_state, command, law, dt, kin)
    return new_state, kin


@_kernel
def gait_update_into(state: FloatArray, command: FloatArray, law: FloatArray, dt: float, kin: FloatArray) -> None:
    """:func:`gait_update` in place: advances ``state`` (5,) and writes the kinematics into ``kin`` (9,).

    Each setpoint is read before it is overwritten, so updating in place gives
    gait_update's values.
    """
    freq = command[C_FREQUENCY]
    omega = _TWO_PI * freq
    phase = state[S_PHASE] + omega * dt
    if not 0.0 <= phase < _TWO_PI:  # the remainder's call only on the step that wraps; the same value
        phase %= _TWO_PI
    ramp = law[L_RAMP]
    offset_rate = (command[C_OFFSET] - state[S_OFFSET]) / dt
    offset_rate = min(max(offset_rate, -ramp), ramp)
    offset = state[S_OFFSET] + offset_rate * dt
    enabled = command[C_ENABLE] != 0.0

    state[S_PHASE] = phase
    state[S_OFFSET] = offset
    limit = law[L_ANGLE_LIMIT]
    max_step = law[L_RATE_LIMIT] * dt
    cos_phase, sin_phase = math.cos(phase), math.sin(phase)
    for j in range(3):
        if enabled:
            # sin and cos of Phi + phi_i by the angle-addition formulas
            sin_arg = sin_phase * law[L_PHASE_COS + j] + cos_phase * law[L_PHASE_SIN + j]
            cos_arg = cos_phase * law[L_PHASE_COS + j] - sin_phase * law[L_PHASE_SIN + j]
            amp = law[L_AMPLITUDE + j]
            angle = offset + amp * sin_arg
            rate = offset_rate + amp * omega * cos_arg
            accel = -amp * omega * omega * sin_arg
        else:
            angle = offset
            rate = offset_rate
            accel = 0.0
        if angle > limit or angle < -limit:
            angle = min(max(angle, -limit), limit)
            rate = 0.0
            accel = 0.0
        previous = state[S_SETPOINT + j]
        change = angle - previous
        if change > max_step or change < -max_step:
            change = min(max(change, -max_step), max_step)
            angle = previous + change
            rate = change / dt
            accel = 0.0
        state[S_SETPOINT + j] = angle
        kin[j] = angle
        kin[3 + j] = rate
        kin[6 + j] = accel

