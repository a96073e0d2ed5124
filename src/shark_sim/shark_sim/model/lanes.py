"""RK4 steps of LANES vehicles at once: lane by lane, the operations of dynamics._rk4_stages_into.

A batch's vehicles that share one parameter vector step together: each quantity of
the step is a row of LANES values in one flat scratch array (``rows[r * LANES + l]``,
row r of vehicle l), the parameters are one tuple of values, and the state derivative
is dynamics.x_dot_values, the function the single vehicle's step takes, called once
per lane in a loop over the lanes. Such a loop compiles to vector instructions (AVX2:
four lanes an instruction) where every row sits at a constant offset from the others
and the loop's body holds no loop and no call; so the library's atan, atan2, cos and
sin, which have no vector form here, run in loops of their own, and the quantities
that change from stage to stage (the stage's tail force, its derivative) are copied
into rows of their own. Every lane takes the same operations in the same order as
the single vehicle's step, so the states are the same to the bit
(tests/shark_sim/test_lanes.py); the batch of 1000 cases took 1.38 times as many
case-steps per CPU second on one thread as one vehicle at a time (docs/benchmarks.md).

Only formulations without the tail's flow terms (dynamics.flow_terms_on) step here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba.extending import overload
from numba.np.unsafe.ndarray import to_fixed_tuple
from numpy.typing import NDArray

from shark_sim.jit import cached_njit
from shark_sim.model import dynamics as dyn

FloatArray = NDArray[np.float64]

LANES = 16  # vehicles a block; 32 ran 2 % faster in a scratch loop, 8 took 10 % longer

# The scratch rows, each LANES values: the state, the stage's state, k1..k4, the stage's derivative,
# the tail force at the step's three times (dynamics.TAU_ROW's slots) and at the stage's, the fins (port,
# starboard, rad), the weight's position (m), M^-1 on MASS_PATTERN, the cosines and sines of roll, pitch and
# yaw at the step's start and at the stage's, and the surfaces' flow angles (rad).
R_X = 0
R_Y = R_X + dyn.N_STATE
R_K = R_Y + dyn.N_STATE
R_RATE = R_K + 4 * dyn.N_STATE
R_TAU = R_RATE + dyn.N_STATE
R_TAU_STAGE = R_TAU + 3 * 6
R_FINS = R_TAU_STAGE + 6
R_X_W = R_FINS + 2
R_M_INV = R_X_W + 1
R_TRIG_START = R_M_INV + 10
R_TRIG = R_TRIG_START + 6
R_ANGLES = R_TRIG + 6
N_ROWS = R_ANGLES + 3

_STEP_OPTIONS: dict[str, Any] = {'nogil': True, 'error_model': 'numpy', '_nrt': False}
_kernel = cached_njit(**_STEP_OPTIONS)
_inline = cached_njit(inline='always', **_STEP_OPTIONS)


_N_PARAMS = dyn.N_PARAMS


def shared_parameters(prm: FloatArray) -> tuple[float, ...]:
    """The packed parameter vector ``prm`` (N_PARAMS,) as the tuple :func:`rk4_lanes_into` takes.

    Values, not an array: the loops over the lanes read them as they read any other value, where an
    array's entries would have to be checked against every row the loop writes. Plain Python here (as
    every kernel is with NUMBA_DISABLE_JIT=1); compiled, numba's to_fixed_tuple (:func:`_shared_parameters`).
    """
    return tuple(prm.tolist())


@overload(shared_parameters)
def _shared_parameters(prm: Any) -> Any:
    """:func:`shared_parameters` in compiled code."""
    def as_tuple(prm: Any) -> Any:
        # An intrinsic: its stub lists the typing context numba passes it besides the call's arguments.
        return to_fixed_tuple(prm, _N_PARAMS)  # type: ignore[call-arg]

    return as_tuple


@_inline
def _state(rows: FloatArray, row: int, lane: int) -> dyn.StateVector:
    """The 12 values of rows ``row`` to ``row + 11`` of ``lane``."""
    at = row * LANES + lane
    return (rows[at], rows[at + LANES], rows[at + 2 * LANES], rows[at + 3 * LANES], rows[at + 4 * LANES],
            rows[at + 5 * LANES], rows[at + 6 * LANES], rows[at + 7 * LANES], rows[at + 8 * LANES],
            rows[at + 9 * LANES], rows[at + 10 * LANES], rows[at + 11 * LANES])


@_inline
def _put_state(rows: FloatArray, row: int, lane: int, values: dyn.StateVector) -> None:
    """``values`` into rows ``row`` to ``row + 11`` of ``lane``, written out: no loop in a loop over the lanes."""
    at = row * LANES + lane
    rows[at] = values[0]
    rows[at + LANES] = values[1]
    rows[at + 2 * LANES] = values[2]
    rows[at + 3 * LANES] = values[3]
    rows[at + 4 * LANES] = values[4]
    rows[at + 5 * LANES] = values[5]
    rows[at + 6 * LANES] = values[6]
    rows[at + 7 * LANES] = values[7]
    rows[at + 8 * LANES] = values[8]
    rows[at + 9 * LANES] = values[9]
    rows[at + 10 * LANES] = values[10]
    rows[at + 11 * LANES] = values[11]


@_kernel
def load_vehicle(rows: FloatArray, lane: int, x: FloatArray, fins: FloatArray, x_w: float, m_inv: FloatArray) -> None:
    """One vehicle into ``lane`` of a block's scratch ``rows`` (N_ROWS * LANES,): state ``x`` (12,), fins (2,) rad,
    weight ``x_w`` m, M^-1 (6, 6)."""
    for i in range(dyn.N_STATE):
        rows[(R_X + i) * LANES + lane] = x[i]
    put_fins(rows, lane, fins[0], fins[1])
    rows[R_X_W * LANES + lane] = x_w
    pattern = dyn.m_inv_pattern(m_inv)
    for i in range(10):
        rows[(R_M_INV + i) * LANES + lane] = pattern[i]


@_inline
def put_fins(rows: FloatArray, lane: int, port: float, starboard: float) -> None:
    """The fin angles (rad) ``lane`` holds over the next step."""
    rows[R_FINS * LANES + lane] = port
    rows[(R_FINS + 1) * LANES + lane] = starboard


@_inline
def put_tail_force(rows: FloatArray, lane: int, slot: int, tau: FloatArray) -> None:
    """The tail's reactive force ``tau`` (6,), N and N m, at the step's time ``slot`` (0: t, 1: t + dt/2, 2: t + dt)."""
    for i in range(6):
        rows[(R_TAU + 6 * slot + i) * LANES + lane] = tau[i]


@_inline
def carry_tail_force(rows: FloatArray) -> None:
    """The tail force at the step's end becomes the next step's start (the timed step's slot 2 to slot 0)."""
    for i in range(6 * LANES):
        rows[R_TAU * LANES + i] = rows[(R_TAU + 2 * 6) * LANES + i]


@_inline
def state_into(rows: FloatArray, lane: int, out: FloatArray) -> None:
    """``lane``'s state (12,) into ``out``."""
    for i in range(dyn.N_STATE):
        out[i] = rows[(R_X + i) * LANES + lane]


@_kernel
def rk4_lanes_into(rows: FloatArray, prm: tuple[float, ...], slots: NDArray[np.int64], dt: float) -> None:
    """One RK4 step of ``dt`` s for every lane, in place: dynamics._rk4_stages_into's operations, lane by lane.

    ``prm`` is the packed parameter vector as a tuple (all lanes share it); stage s takes
    the tail force in slot ``slots[s]`` (dynamics.HELD_SLOTS or TIMED_SLOTS), the fins,
    the weight and M^-1 from the rows as loaded.
    """
    half = 0.5 * dt
    for lane in range(LANES):
        x = _state(rows, R_X, lane)
        _put_state(rows, R_Y, lane, x)
        for a in range(3):
            angle = x[3 + a]
            rows[(R_TRIG_START + 2 * a) * LANES + lane] = math.cos(angle)
            rows[(R_TRIG_START + 2 * a + 1) * LANES + lane] = math.sin(angle)
    for i in range(6 * LANES):
        rows[R_TRIG * LANES + i] = rows[R_TRIG_START * LANES + i]
    for stage in range(4):
        slot = slots[stage]
        if stage == 0 or slot != slots[stage - 1]:  # a held step's stages all take slot 0: copied once
            for i in range(6 * LANES):
                rows[R_TAU_STAGE * LANES + i] = rows[(R_TAU + 6 * slot) * LANES + i]
        for lane in range(LANES):
            y = _state(rows, R_Y, lane)
            angles = dyn.surface_flow_angles(prm, (y[6], y[7], y[8], y[9], y[10], y[11]))
            for a in range(3):
                rows[(R_ANGLES + a) * LANES + lane] = angles[a]
        c = dt if stage == 2 else half
        _stage_rates(rows, prm, c, stage < 3)
        for i in range(dyn.N_STATE * LANES):
            rows[(R_K + dyn.N_STATE * stage) * LANES + i] = rows[R_RATE * LANES + i]
        if stage < 3:
            # The stage's cosines and sines from the series where the angle moved by little; as cos_sin_on does,
            # the library's of the stage's angle where it moved by more.
            for lane in range(LANES):
                for a in range(3):
                    d = c * rows[(R_RATE + 3 + a) * LANES + lane]
                    if not abs(d) <= dyn.SMALL_ANGLE_STEP:
                        angle = rows[(R_Y + 3 + a) * LANES + lane]
                        rows[(R_TRIG + 2 * a) * LANES + lane] = math.cos(angle)
                        rows[(R_TRIG + 2 * a + 1) * LANES + lane] = math.sin(angle)
    sixth = dt / 6.0
    for lane in range(LANES):
        x = _state(rows, R_X, lane)
        k1 = _state(rows, R_K, lane)
        k2 = _state(rows, R_K + dyn.N_STATE, lane)
        k3 = _state(rows, R_K + 2 * dyn.N_STATE, lane)
        k4 = _state(rows, R_K + 3 * dyn.N_STATE, lane)
        _put_state(rows, R_X, lane, _rk4_update(x, k1, k2, k3, k4, sixth))


@_inline
def _rk4_update(x: dyn.StateVector, k1: dyn.StateVector, k2: dyn.StateVector, k3: dyn.StateVector,
                k4: dyn.StateVector, sixth: float) -> dyn.StateVector:
    """x + (dt / 6) (k1 + 2 k2 + 2 k3 + k4), summed left to right as _rk4_stages_into's update."""
    return (x[0] + sixth * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + sixth * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x[2] + sixth * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x[3] + sixth * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            x[4] + sixth * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            x[5] + sixth * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            x[6] + sixth * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            x[7] + sixth * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
            x[8] + sixth * (k1[8] + 2.0 * k2[8] + 2.0 * k3[8] + k4[8]),
            x[9] + sixth * (k1[9] + 2.0 * k2[9] + 2.0 * k3[9] + k4[9]),
            x[10] + sixth * (k1[10] + 2.0 * k2[10] + 2.0 * k3[10] + k4[10]),
            x[11] + sixth * (k1[11] + 2.0 * k2[11] + 2.0 * k3[11] + k4[11]))


@_kernel
def _stage_rates(rows: FloatArray, prm: tuple[float, ...], c: float, moves_on: bool) -> None:
    """Every lane's state derivative at its stage state into the rate rows; with ``moves_on`` the next stage's
    state x + c k and its attitude's cosines and sines by the series (the fix-up for large steps follows).

    The loop that compiles to vector instructions: every row it touches is at a constant offset.
    """
    for lane in range(LANES):
        y = _state(rows, R_Y, lane)
        tau_c = (rows[R_TAU_STAGE * LANES + lane], rows[(R_TAU_STAGE + 1) * LANES + lane],
                 rows[(R_TAU_STAGE + 2) * LANES + lane], rows[(R_TAU_STAGE + 3) * LANES + lane],
                 rows[(R_TAU_STAGE + 4) * LANES + lane], rows[(R_TAU_STAGE + 5) * LANES + lane])
        fins = (rows[R_FINS * LANES + lane], rows[(R_FINS + 1) * LANES + lane])
        angles = (rows[R_ANGLES * LANES + lane], rows[(R_ANGLES + 1) * LANES + lane],
                  rows[(R_ANGLES + 2) * LANES + lane])
        m = R_M_INV * LANES + lane
        m_inv = (rows[m], rows[m + LANES], rows[m + 2 * LANES], rows[m + 3 * LANES], rows[m + 4 * LANES],
                 rows[m + 5 * LANES], rows[m + 6 * LANES], rows[m + 7 * LANES], rows[m + 8 * LANES],
                 rows[m + 9 * LANES])
        t = R_TRIG * LANES + lane
        rate = dyn.x_dot_values(y, prm, tau_c, (0.0, 0.0, 0.0), fins, angles, rows[R_X_W * LANES + lane], m_inv,
                                rows[t], rows[t + LANES], rows[t + 2 * LANES], rows[t + 3 * LANES],
                                rows[t + 4 * LANES], rows[t + 5 * LANES])
        _put_state(rows, R_RATE, lane, rate)
        if moves_on:
            x = _state(rows, R_X, lane)
            _put_state(rows, R_Y, lane, _stage_state(x, rate, c))
            s = R_TRIG_START * LANES + lane
            cphi, sphi = dyn.cos_sin_series_on(rows[s], rows[s + LANES], c * rate[3])
            cth, sth = dyn.cos_sin_series_on(rows[s + 2 * LANES], rows[s + 3 * LANES], c * rate[4])
            cpsi, spsi = dyn.cos_sin_series_on(rows[s + 4 * LANES], rows[s + 5 * LANES], c * rate[5])
            rows[t] = cphi
            rows[t + LANES] = sphi
            rows[t + 2 * LANES] = cth
            rows[t + 3 * LANES] = sth
            rows[t + 4 * LANES] = cpsi
            rows[t + 5 * LANES] = spsi


@_inline
def _stage_state(x: dyn.StateVector, k: dyn.StateVector, c: float) -> dyn.StateVector:
    """x + c k, entry by entry."""
    return (x[0] + c * k[0], x[1] + c * k[1], x[2] + c * k[2], x[3] + c * k[3], x[4] + c * k[4], x[5] + c * k[5],
            x[6] + c * k[6], x[7] + c * k[7], x[8] + c * k[8], x[9] + c * k[9], x[10] + c * k[10],
            x[11] + c * k[11])
