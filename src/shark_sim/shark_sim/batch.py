"""Batch simulation: thousands of gait-driven sharks stepped at once.

Each vehicle runs the gait law of shark_control and the dynamics of
shark_sim.model.dynamics, the same compiled functions the nodes use; the loop over
vehicles runs in parallel threads and the loop over steps stays in compiled code.
Vehicles that share a parameter row step sixteen at once (shark_sim.model.lanes), in
vector instructions, to the same bits as one at a time.

A case's joints either follow the gait law exactly (the paper's kinematic tail, used
for the reproduction) or go the way they go in the node graph: the gait law sampled
once per servo frame into setpoints, which the simulator's servo model follows. The
kinematic tail is either held over each step, as the simulator holds its inputs, or
taken at each RK4 stage's own time, which keeps the integration fourth order in the
step and so lets the reproduction take steps of several milliseconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from enum import Enum
from typing import Any

import numba
import numpy as np
from numba import prange
from numpy.typing import NDArray

from shark_control import gait
from shark_description.parameters import FormulationName, SharkParameters
from shark_sim import servo
from shark_sim.jit import cached_njit
from shark_sim.model import dynamics as dyn
from shark_sim.model import lanes
from shark_sim.model.vehicle import DofSet, pack

FloatArray = NDArray[np.float64]
Progress = Callable[[float], None]


class Actuation(Enum):
    """How the commanded gait reaches the joints and fins."""

    KINEMATIC = 'kinematic'  # joints and fins take the gait law's values at every step, held over it
    # The gait law's values at each RK4 stage's time (t, t + dt/2, t + dt), as a known function of time
    # drives an ODE: fourth order in dt where held kinematics give first (dynamics.rk4_step_timed).
    KINEMATIC_STAGES = 'kinematic_stages'
    SERVO = 'servo'  # setpoints once per servo frame, followed by the servo model, as in the graph


@dataclass(frozen=True)
class Case:
    """One simulated run from rest.

    Attributes:
        name: Unique label.
        frequency: Tail-beat frequency, Hz.
        offset: Gait offset, rad (positive swings the tail to port).
        fin_angle: Both pectoral fins, rad (positive dives).
        dofs: Free degrees of freedom.
        weight_position: Movable weight, m forward of neutral.
        link_length: Overrides the parameter set's tail link length, m.
        initial_depth: Depth of the CG at the start, m; deep enough by default that
            no experiment reaches the surface.
        actuation: Kinematic joints (the paper's model; held over each step, or at the RK4 stages'
            times) or the graph's servo path.
        formulation: Which of the parameter set's formulations the case runs.

    """

    name: str
    frequency: float
    offset: float = 0.0
    fin_angle: float = 0.0
    dofs: DofSet = DofSet.FULL
    weight_position: float = 0.0
    link_length: float | None = None
    initial_depth: float = 10.0
    actuation: Actuation = Actuation.KINEMATIC
    formulation: FormulationName = FormulationName.EMULATOR


@dataclass(frozen=True)
class Trajectories:
    """Sampled states of a batch.

    Attributes:
        t: Sample times (S,), s.
        x: States (N, S, 12): eta (NED m, rad) then nu (body m/s, rad/s).
        cases: The N cases, in order.

    """

    t: FloatArray
    x: FloatArray
    cases: tuple[Case, ...]

    def index(self, name: str) -> int:
        """Row of the case called ``name``."""
        for i, case in enumerate(self.cases):
            if case.name == name:
                return i
        msg = f'no case named {name!r}'
        raise KeyError(msg)


@cached_njit(nogil=True, error_model='numpy', inline='always')
def _drive_into(g: np.ndarray, command: np.ndarray, law: np.ndarray, bank: np.ndarray, servo_limits: np.ndarray,
                fins: np.ndarray, frame: int, step: int, dt: float, kin: np.ndarray, surfaces: np.ndarray) -> None:
    """One vehicle's joints (``kin``, 9) and fins (``surfaces``, 2) held over global step ``step``, in place.

    ``frame`` 0: the gait law's kinematic joints at the step's end, the fins as commanded. Otherwise the
    gait node's frames every ``frame`` steps into the servo bank ``bank``, which the servo model follows.
    """
    if frame == 0:
        gait.gait_update_into(g, command, law, dt, kin)
        return
    if step % frame == 0:
        # As the gait node does each frame: advance the law over the frame, send position and rate.
        gait.gait_update_into(g, command, law, frame * dt, kin)
        for j in range(3):
            bank[j, servo.S_TARGET] = kin[j]
            bank[j, servo.S_TARGET_RATE] = kin[3 + j]
            bank[j, servo.S_AGE] = 0.0
        for j in range(2):
            bank[3 + j, servo.S_TARGET] = fins[j]
            bank[3 + j, servo.S_TARGET_RATE] = 0.0
            bank[3 + j, servo.S_AGE] = 0.0
    servo.servo_step_into(bank, servo_limits, dt)
    servo.vehicle_inputs_into(bank, kin, surfaces)


@cached_njit(nogil=True, error_model='numpy', inline='always')
def _timed_drive_into(g: np.ndarray, command: np.ndarray, law: np.ndarray, dt: float, half_state: np.ndarray,
                      kin_half: np.ndarray, kin: np.ndarray) -> None:
    """The kinematic joints at a step's middle (``kin_half``) and end (``kin``): the law over half the step from
    the step's start (in ``half_state``), then over the whole step (in ``g``)."""
    for j in range(gait.N_GAIT_STATE):
        half_state[j] = g[j]
    gait.gait_update_into(half_state, command, law, 0.5 * dt, kin_half)
    gait.gait_update_into(g, command, law, dt, kin)


@cached_njit(parallel=True, nogil=True, error_model='numpy')
def _advance(runs: np.ndarray, states: np.ndarray, gait_states: np.ndarray, servos: np.ndarray,
             kinematics: np.ndarray, prm: np.ndarray, commands: np.ndarray, law: np.ndarray, fins: np.ndarray,
             x_w: np.ndarray, mask: np.ndarray, servo_limits: np.ndarray, frame: np.ndarray, timed: np.ndarray,
             first_step: int, dt: float, steps_per_sample: int, samples: np.ndarray, first_sample: int,
             end_sample: int) -> None:
    """Run gait plus dynamics for the vehicles ``runs`` (indices), in place, recording a sample every
    ``steps_per_sample`` steps.

    ``states`` (N, 12), ``gait_states`` (N, 5), ``servos`` (N, 5, servo.N_COLUMNS) and
    ``kinematics`` (N, 9, the joints' at the last step's end) advance in place; ``samples``
    (N, S, 12) receives the states after each sample period in columns ``first_sample`` to
    ``end_sample`` (exclusive). The bank is each vehicle's servos (tail joints, then fins)
    and ``frame`` (N,) its steps per setpoint frame, 0 for kinematic joints; frames fall on
    global steps ``first_step + k`` that are multiples of ``frame``. Kinematic joints with
    ``timed`` (N,) nonzero are taken at the RK4 stages' times (Actuation.KINEMATIC_STAGES).

    Threads split the runs (prange); each run's steps run in compiled code with
    scratch allocated once per run, so the step loop allocates nothing. Each run is one call
    (:func:`_advance_run`), which numba compiles once rather than as a parallel loop's body.
    """
    for r in prange(runs.shape[0]):
        _advance_run(runs[r], states, gait_states, servos, kinematics, prm, commands, law, fins, x_w, mask,
                     servo_limits, frame, timed, first_step, dt, steps_per_sample, samples, first_sample, end_sample)


@cached_njit(nogil=True, error_model='numpy')
def _advance_run(i: int, states: np.ndarray, gait_states: np.ndarray, servos: np.ndarray, kinematics: np.ndarray,
                 prm: np.ndarray, commands: np.ndarray, law: np.ndarray, fins: np.ndarray, x_w: np.ndarray,
                 mask: np.ndarray, servo_limits: np.ndarray, frame: np.ndarray, timed: np.ndarray, first_step: int,
                 dt: float, steps_per_sample: int, samples: np.ndarray, first_sample: int, end_sample: int) -> None:
    """Run ``i`` through :func:`_advance`'s steps."""
    x = states[i]
    g = gait_states[i]
    bank = servos[i]
    prm_i = prm[i]
    command = commands[i]
    # M^-1 depends on the weight and the DOF set only, both fixed for a case.
    m_inv = dyn.masked_inverse(dyn.mass_matrix(prm_i, x_w[i]), mask[i])
    work = np.empty((dyn.RK4_ROWS, dyn.N_STATE))
    kin = kinematics[i]
    on_stages = timed[i] != 0
    half_state = np.empty(gait.N_GAIT_STATE)
    kin_half = np.empty(dyn.N_KIN)
    if on_stages:
        dyn.tail_inputs_into(prm_i, kin, work)
    surfaces = fins[i].copy()
    step = first_step
    for sample in range(first_sample, end_sample):
        for _ in range(steps_per_sample):
            if on_stages:
                _timed_drive_into(g, command, law, dt, half_state, kin_half, kin)
                dyn.rk4_step_timed_into(x, prm_i, kin_half, kin, surfaces, x_w[i], m_inv, dt, work, x)
            else:
                _drive_into(g, command, law, bank, servo_limits, fins[i], frame[i], step, dt, kin, surfaces)
                dyn.rk4_step_into(x, prm_i, kin, surfaces, x_w[i], m_inv, dt, work, x)
            step += 1
        samples[i, sample] = x


@cached_njit(parallel=True, nogil=True, error_model='numpy')
def _advance_lanes(blocks: np.ndarray, states: np.ndarray, gait_states: np.ndarray, servos: np.ndarray,
                   kinematics: np.ndarray, prm: np.ndarray, commands: np.ndarray, law: np.ndarray, fins: np.ndarray,
                   x_w: np.ndarray, mask: np.ndarray, servo_limits: np.ndarray, frame: np.ndarray, timed: np.ndarray,
                   first_step: int, dt: float, steps_per_sample: int, samples: np.ndarray, first_sample: int,
                   end_sample: int) -> None:
    """:func:`_advance` for ``blocks`` (B, lanes.LANES) of runs, each block's runs stepped at once.

    A block's runs share one parameter row and stepping scheme (:func:`_lane_blocks`); each
    step drives every run's joints and fins as _advance does, takes each one's tail force,
    then steps them all with lanes.rk4_lanes_into. The same states as _advance, to the bit.
    Threads split the blocks; each block is one call (:func:`_advance_block`), which numba
    compiles once rather than as a parallel loop's body.
    """
    for b in prange(blocks.shape[0]):
        _advance_block(blocks[b], states, gait_states, servos, kinematics, prm, commands, law, fins, x_w, mask,
                       servo_limits, frame, timed, first_step, dt, steps_per_sample, samples, first_sample, end_sample)


@cached_njit(nogil=True, error_model='numpy')
def _advance_block(block: np.ndarray, states: np.ndarray, gait_states: np.ndarray, servos: np.ndarray,
                   kinematics: np.ndarray, prm: np.ndarray, commands: np.ndarray, law: np.ndarray, fins: np.ndarray,
                   x_w: np.ndarray, mask: np.ndarray, servo_limits: np.ndarray, frame: np.ndarray, timed: np.ndarray,
                   first_step: int, dt: float, steps_per_sample: int, samples: np.ndarray, first_sample: int,
                   end_sample: int) -> None:
    """One block's runs (lanes.LANES indices in ``block``) through :func:`_advance_lanes`' steps."""
    rows = np.zeros(lanes.N_ROWS * lanes.LANES)
    shared = lanes.shared_parameters(prm[block[0]])
    on_stages = timed[block[0]] != 0
    slots = dyn.TIMED_SLOTS if on_stages else dyn.HELD_SLOTS
    tail = np.empty(6)
    half_state = np.empty(gait.N_GAIT_STATE)
    kin_half = np.empty(dyn.N_KIN)
    surfaces = np.empty((lanes.LANES, 2))
    for lane in range(lanes.LANES):
        i = block[lane]
        m_inv = dyn.masked_inverse(dyn.mass_matrix(prm[i], x_w[i]), mask[i])
        lanes.load_vehicle(rows, lane, states[i], fins[i], x_w[i], m_inv)
        surfaces[lane, 0] = fins[i, 0]
        surfaces[lane, 1] = fins[i, 1]
        if on_stages:
            dyn.tau_tail_into(prm[i], kinematics[i], tail)
            lanes.put_tail_force(rows, lane, 0, tail)
    step = first_step
    for sample in range(first_sample, end_sample):
        for _ in range(steps_per_sample):
            for lane in range(lanes.LANES):
                i = block[lane]
                kin = kinematics[i]
                if on_stages:
                    _timed_drive_into(gait_states[i], commands[i], law, dt, half_state, kin_half, kin)
                    dyn.tau_tail_into(prm[i], kin_half, tail)
                    lanes.put_tail_force(rows, lane, 1, tail)
                    dyn.tau_tail_into(prm[i], kin, tail)
                    lanes.put_tail_force(rows, lane, 2, tail)
                else:
                    _drive_into(gait_states[i], commands[i], law, servos[i], servo_limits, fins[i], frame[i], step,
                                dt, kin, surfaces[lane])
                    dyn.tau_tail_into(prm[i], kin, tail)
                    lanes.put_tail_force(rows, lane, 0, tail)
                    lanes.put_fins(rows, lane, surfaces[lane, 0], surfaces[lane, 1])
            lanes.rk4_lanes_into(rows, shared, slots, dt)
            if on_stages:
                lanes.carry_tail_force(rows)
            step += 1
        for lane in range(lanes.LANES):
            lanes.state_into(rows, lane, samples[block[lane], sample])
    for lane in range(lanes.LANES):
        lanes.state_into(rows, lane, states[block[lane]])


def _lane_blocks(prm: FloatArray, timed: NDArray[np.uint8]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The runs that step lanes.LANES at a time, as blocks (B, LANES) in the given order, and the others (singles).

    A block's runs share their parameter row and stepping scheme (held or timed tail); a group
    of such runs fills as many blocks as it can, and what is left of it steps one by one, as do
    runs whose formulation has the tail's flow terms (lanes takes none).
    """
    groups: dict[tuple[bytes, int], list[int]] = {}
    singles: list[int] = []
    for i, row in enumerate(prm):
        if dyn.flow_terms_on(row):
            singles.append(i)
        else:
            groups.setdefault((row.tobytes(), int(timed[i])), []).append(i)
    blocks: list[list[int]] = []
    for members in groups.values():
        whole = len(members) - len(members) % lanes.LANES
        blocks += [members[k:k + lanes.LANES] for k in range(0, whole, lanes.LANES)]
        singles += members[whole:]
    return (np.array(blocks, dtype=np.int64).reshape(len(blocks), lanes.LANES),
            np.array(sorted(singles), dtype=np.int64))


@contextmanager
def _threads(count: int) -> Iterator[None]:
    """Within the block, the parallel kernels called from this thread run on ``count`` numba threads."""
    previous = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def _threads_for(runs: int) -> int:
    """Numba threads for ``runs`` runs: no more than there are runs.

    A thread with no run still meets the others at the end of every compiled call, and OpenMP's
    threads spin while they wait there: a single case stepped ten steps a call (simulate_legs, for
    the mission's summary) took 7.9 ms of CPU a call on two threads, 26 us on one (a loaded machine).
    """
    return max(1, min(numba.get_num_threads(), runs))


def _advance_all(blocks: NDArray[np.int64], singles: NDArray[np.int64], *arrays: Any) -> None:
    """One chunk of every run: :func:`_advance_lanes` for the blocks, then :func:`_advance` for the singles.

    ``arrays``: the kernels' arguments after their first. Each kernel runs on no more threads than it has
    blocks or runs (_threads_for).
    """
    if len(blocks):
        with _threads(_threads_for(len(blocks))):
            _advance_lanes(blocks, *arrays)
    if len(singles):
        with _threads(_threads_for(len(singles))):
            _advance(singles, *arrays)


# Progress is reported this many times over a run at most; each report ends one
# compiled call, so fewer chunks mean fewer thread start-ups and barriers.
_PROGRESS_CHUNKS = 100


def simulate(params: SharkParameters, cases: Sequence[Case], duration: float, dt: float = 1e-3,
             sample_period: float = 0.02, progress: Progress | None = None) -> Trajectories:
    """Simulate every case from rest for ``duration`` s with RK4 steps of ``dt`` s.

    Args:
        params: The robot's parameter set.
        cases: The runs; each starts at rest, level, at its initial depth.
        duration: Simulated time, s.
        dt: Integration step, s.
        sample_period: Recording interval, s (a whole number of steps).
        progress: Called with the completed fraction of each sample, after the
            chunk holding it (at most 100 chunks a run).

    Raises:
        ValueError: a bad step, interval or empty batch, or a servo frame that is
            not a whole number of steps.

    """
    if not cases:
        raise ValueError('cases: empty batch')
    if not (dt > 0.0 and math.isfinite(dt)):
        msg = f'dt: must be a positive finite step, got {dt!r} s'
        raise ValueError(msg)
    steps_per_sample = round(sample_period / dt)
    if steps_per_sample < 1 or abs(steps_per_sample * dt - sample_period) > 1e-9:
        msg = f'sample_period: must be a whole number of {dt} s steps, got {sample_period} s'
        raise ValueError(msg)
    n_samples = round(duration / sample_period)
    frame_steps = round(1.0 / (params.joint_servo.update_rate * dt))
    if any(case.actuation is Actuation.SERVO for case in cases) and (
            frame_steps < 1 or abs(frame_steps * dt * params.joint_servo.update_rate - 1.0) > 1e-9):
        msg = (f'joint_servo.update_rate: a servo frame of 1/{params.joint_servo.update_rate:g} s '
               f'must be a whole number of {dt} s steps')
        raise ValueError(msg)
    # Cases that differ in their names only run once: each case's steps depend on its own inputs alone
    # (tests/shark_sim/test_batch.py), so a copy of the row is the very trajectory it would have had.
    # The reproduction's groups share 43 of their 342 cases this way (surge and speed at offset 0, ...).
    distinct: dict[Case, int] = {}
    rows = [distinct.setdefault(replace(case, name=''), len(distinct)) for case in cases]
    # prange gives each thread one contiguous block of the runs; dealt out in turn, every block gets the
    # same mix of cheap and costly cases (the reproduction lists its cheaper surge-sway-yaw cases first:
    # in order, its two halves took 0.27 and 0.35 CPU s for 4 sim s on one thread, dealt out 0.34 and 0.33).
    threads = _threads_for(len(distinct))
    order = [k for first in range(threads) for k in range(first, len(distinct), threads)]
    slot = {k: j for j, k in enumerate(order)}
    everything = list(distinct)
    runs = [everything[k] for k in order]
    rows = [slot[k] for k in rows]
    frame = np.array([frame_steps if case.actuation is Actuation.SERVO else 0 for case in runs], dtype=np.int64)
    timed = np.array([case.actuation is Actuation.KINEMATIC_STAGES for case in runs], dtype=np.uint8)
    servo_limits = np.vstack([servo.limits(params.joint_servo, 3), servo.limits(params.fin_servo, 2)])
    n = len(runs)
    prm = np.stack([pack(params, case.link_length, case.formulation) for case in runs])
    commands = np.array([[case.frequency, case.offset, 1.0] for case in runs])
    fins = np.array([[case.fin_angle, case.fin_angle] for case in runs])
    x_w = np.array([case.weight_position for case in runs])
    mask = np.stack([case.dofs.mask for case in runs])
    law = gait.law_vector(params.gait, params.joint_servo)

    states = np.zeros((n, dyn.N_STATE))
    states[:, 2] = [case.initial_depth for case in runs]
    gait_states = np.zeros((n, gait.N_GAIT_STATE))
    servos = np.tile(servo.at_rest(5), (n, 1, 1))
    kinematics = np.zeros((n, dyn.N_KIN))  # from rest: the tail straight and still
    samples = np.empty((n, n_samples + 1, dyn.N_STATE))
    samples[:, 0] = states
    blocks, singles = _lane_blocks(prm, timed)
    chunk = max(1, -(-n_samples // _PROGRESS_CHUNKS))
    for first in range(1, n_samples + 1, chunk):
        last = min(first + chunk, n_samples + 1)
        _advance_all(blocks, singles, states, gait_states, servos, kinematics, prm, commands, law, fins, x_w, mask,
                     servo_limits, frame, timed, (first - 1) * steps_per_sample, dt, steps_per_sample, samples, first,
                     last)
        if progress is not None:
            for k in range(first, last):
                progress(k / n_samples)
    t = np.arange(n_samples + 1, dtype=np.float64) * sample_period
    in_order = rows == list(range(len(cases)))
    return Trajectories(t=t, x=samples if in_order else samples[rows], cases=tuple(cases))


@dataclass(frozen=True)
class Leg:
    """One leg of a schedule: commands held for ``duration`` s (frequency Hz, offset and fins rad, weight m).

    ``enable`` False holds the tail still, as a disabled gait node does.
    """

    duration: float
    frequency: float = 0.0
    offset: float = 0.0
    fin_angle: float = 0.0
    weight_position: float = 0.0
    enable: bool = True


def simulate_legs(params: SharkParameters, legs: Sequence[Leg], initial_depth: float, dt: float = 1e-3,
                  weight_period: float = 0.01, dofs: DofSet = DofSet.FULL,
                  formulation: FormulationName = FormulationName.EMULATOR) -> Trajectories:
    """One shark through consecutive legs on the node graph's actuation, sampled every ``weight_period`` s.

    The model's side of a mission: the gait law sampled once per servo frame into
    the servo model (Actuation.SERVO), the fins through their servos, and the
    movable weight on the barycenter device's stepper (homing at power-up, then each
    leg's target), updated every ``weight_period`` s as the barycenter node does.
    The state, the gait's phase and the servos carry over from leg to leg.

    Raises:
        ValueError: a step or period that does not divide the servo frame and the legs.

    """
    from shark_control import stepper  # noqa: PLC0415 - only the schedule needs the device model

    steps_per_sample = round(weight_period / dt)
    frame_steps = round(1.0 / (params.joint_servo.update_rate * dt))
    if steps_per_sample < 1 or abs(steps_per_sample * dt - weight_period) > 1e-9 or frame_steps < 1:
        msg = f'weight_period: must be a whole number of {dt} s steps, got {weight_period} s'
        raise ValueError(msg)
    samples_per_leg = [round(leg.duration / weight_period) for leg in legs]
    n_samples = sum(samples_per_leg)
    prm = pack(params, formulation=formulation)[np.newaxis]
    servo_limits = np.vstack([servo.limits(params.joint_servo, 3), servo.limits(params.fin_servo, 2)])
    law = gait.law_vector(params.gait, params.joint_servo)
    states = np.zeros((1, dyn.N_STATE))
    states[0, 2] = initial_depth
    gait_states = np.zeros((1, gait.N_GAIT_STATE))
    servos = servo.at_rest(5)[np.newaxis].copy()
    mask = dofs.mask[np.newaxis]
    frame = np.array([frame_steps], dtype=np.int64)
    kinematics = np.zeros((1, dyn.N_KIN))
    held = np.zeros(1, dtype=np.uint8)
    only = np.zeros(1, dtype=np.int64)  # the one run, stepped alone
    samples = np.empty((1, n_samples + 1, dyn.N_STATE))
    samples[:, 0] = states
    config = stepper.StepperConfig.from_parameters(params.barycenter)
    device = stepper.power_up(config)
    pending: float | None = None
    sample = 0
    with _threads(1):  # one case: a second thread would only wait (_threads_for)
        for leg, count in zip(legs, samples_per_leg, strict=True):
            commands = np.array([[leg.frequency, leg.offset, 1.0 if leg.enable else 0.0]])
            fins = np.array([[leg.fin_angle, leg.fin_angle]])
            pending = leg.weight_position
            end = sample + count
            while sample < end:
                if pending is not None and device.mode is not stepper.StepperMode.HOMING:
                    device = stepper.with_target(device, config, pending)
                    pending = None
                x_w = np.array([device.position_m(config)])
                # While the weight rests, the rest of the leg is one call; while it moves, one weight period.
                span = 1 if device.moving() or pending is not None else end - sample
                _advance(only, states, gait_states, servos, kinematics, prm, commands, law, fins, x_w, mask,
                         servo_limits, frame, held, sample * steps_per_sample, dt, steps_per_sample, samples,
                         sample + 1, sample + 1 + span)
                for _ in range(span):
                    device = stepper.update(device, config, weight_period)
                sample += span
    t = np.arange(n_samples + 1, dtype=np.float64) * weight_period
    return Trajectories(t=t, x=samples, cases=(Case('legs', 0.0, dofs=dofs, formulation=formulation),))


@dataclass(frozen=True)
class Drive:
    """One recorded run to replay: its inputs over time, from its initial state.

    The simulator node's order at each step is kept: outputs are sampled at time t,
    then the inputs stamped t take effect, then the servos and the vehicle step.

    Attributes:
        initial_state: [eta, nu] (12,) at the first step, NED/FRD, SI.
        initial_servos: Servo bank (servo.N_BANK, 5) at the first step.
        initial_weight: Movable weight at the first step, m.
        tail_steps: (K,) step at which each tail setpoint takes effect (non-decreasing).
        tail_setpoints: (K, 6) joint positions (rad) then rates (rad/s).
        fin_steps: (F,) step of each fin setpoint.
        fin_setpoints: (F, 4) fin positions (port, starboard) then rates.
        weight_steps: (W,) step of each barycenter state.
        weights: (W,) weight positions, m.
        steps: Steps to run.
        dofs: Free degrees of freedom.

    """

    initial_state: FloatArray
    initial_servos: FloatArray
    initial_weight: float
    tail_steps: NDArray[np.int64]
    tail_setpoints: FloatArray
    fin_steps: NDArray[np.int64]
    fin_setpoints: FloatArray
    weight_steps: NDArray[np.int64]
    weights: FloatArray
    steps: int
    dofs: DofSet = DofSet.FULL


@dataclass(frozen=True)
class DrivenRuns:
    """Samples of driven runs: states, body accelerations and specific force at a point.

    Attributes:
        t: Sample times from each run's start (S,), s.
        x: States (N, S, 12), NaN after a run diverged.
        nu_dot: Body accelerations (N, S, 6), m/s^2 and rad/s^2.
        specific_force: (N, S, 3) at the accelerometer's point, FRD, m/s^2.

    """

    t: FloatArray
    x: FloatArray
    nu_dot: FloatArray
    specific_force: FloatArray


@cached_njit(parallel=True, nogil=True, error_model='numpy')
def _advance_driven(states: np.ndarray, servos: np.ndarray, prm: np.ndarray, limits: np.ndarray, mask: np.ndarray,
                    weight0: np.ndarray, tail_steps: np.ndarray, tail_values: np.ndarray, tail_count: np.ndarray,
                    fin_steps: np.ndarray, fin_values: np.ndarray, fin_count: np.ndarray, weight_steps: np.ndarray,
                    weight_values: np.ndarray, weight_count: np.ndarray, point: np.ndarray, dt: float,
                    steps: np.ndarray, steps_per_sample: int, samples: np.ndarray, accelerations: np.ndarray,
                    forces: np.ndarray) -> None:
    """Replay each vehicle's inputs (padded tables, ``*_count`` rows valid) step by step, in place.

    Before the steps ``k * steps_per_sample`` (and after the last step) the state, its
    nu_dot and the specific force at body ``point`` go into sample k. A state that
    diverges (not finite) stops that vehicle; its later samples stay NaN.
    """
    for i in prange(states.shape[0]):
        x = states[i]
        bank = servos[i]
        lim = limits[i]
        prm_i = prm[i]
        x_w = weight0[i]
        m_inv = dyn.masked_inverse(dyn.mass_matrix(prm_i, x_w), mask[i])
        work = np.empty((dyn.RK4_ROWS, dyn.N_STATE))
        kin = np.empty(dyn.N_KIN)
        surfaces = np.empty(2)
        rate = np.empty(dyn.N_STATE)
        servo.vehicle_inputs_into(bank, kin, surfaces)
        kt = 0
        kf = 0
        kw = 0
        for step in range(steps[i] + 1):
            if step % steps_per_sample == 0:
                sample = step // steps_per_sample
                dyn.tail_inputs_into(prm_i, kin, work)
                dyn.x_dot_into(x, prm_i, work[dyn.TAU_ROW], work, dyn.GEO_ROW, surfaces, x_w, m_inv, rate)
                f = dyn.specific_force(x, rate[6:], point[0], point[1], point[2], prm_i[dyn.P_G])
                for j in range(dyn.N_STATE):
                    samples[i, sample, j] = x[j]
                for j in range(6):
                    accelerations[i, sample, j] = rate[6 + j]
                for j in range(3):
                    forces[i, sample, j] = f[j]
            if step == steps[i] or not math.isfinite(x.sum()):
                break
            while kt < tail_count[i] and tail_steps[i, kt] <= step:
                for j in range(3):
                    bank[j, servo.S_TARGET] = tail_values[i, kt, j]
                    bank[j, servo.S_TARGET_RATE] = tail_values[i, kt, 3 + j]
                kt += 1
            while kf < fin_count[i] and fin_steps[i, kf] <= step:
                for j in range(2):
                    bank[3 + j, servo.S_TARGET] = fin_values[i, kf, j]
                    bank[3 + j, servo.S_TARGET_RATE] = fin_values[i, kf, 2 + j]
                kf += 1
            moved = False
            while kw < weight_count[i] and weight_steps[i, kw] <= step:
                moved = moved or weight_values[i, kw] != x_w
                x_w = weight_values[i, kw]
                kw += 1
            if moved:
                m_inv = dyn.masked_inverse(dyn.mass_matrix(prm_i, x_w), mask[i])
            servo.servo_step_into(bank, lim, dt)
            servo.vehicle_inputs_into(bank, kin, surfaces)
            dyn.rk4_step_into(x, prm_i, kin, surfaces, x_w, m_inv, dt, work, x)


def _padded(tables: Sequence[NDArray[np.float64] | NDArray[np.int64]], width: int, dtype: type) -> np.ndarray:
    """Stack tables of different lengths into one (N, max length, width) array (width 0: (N, max length))."""
    longest = max(1, *(len(t) for t in tables))
    out: np.ndarray = np.zeros((len(tables), longest, width) if width else (len(tables), longest), dtype=dtype)
    for i, table in enumerate(tables):
        out[i, :len(table)] = table
    return out


def simulate_driven(prms: FloatArray, limits: FloatArray, drives: Sequence[Drive], dt: float,
                    sample_period: float, point: FloatArray) -> DrivenRuns:
    """Replay ``drives`` with one packed parameter vector and servo limits per drive.

    Args:
        prms: (N, N_PARAMS) packed parameters (:func:`shark_sim.model.vehicle.pack`), one row per drive.
        limits: (N, servo.N_BANK, 3) servo limits (:func:`shark_sim.servo.bank_limits`).
        drives: The N recorded runs.
        dt: Integration step, s.
        sample_period: Output interval, s (a whole number of steps).
        point: Body point (3,) of the accelerometer, FRD, m.

    Raises:
        ValueError: no drives, mismatched rows, or a sample period that is not a whole number of steps.

    """
    n = len(drives)
    if not n or prms.shape[0] != n or limits.shape[0] != n:
        msg = f'drives: need one parameter row and one limit row per drive, got {n}, {prms.shape}, {limits.shape}'
        raise ValueError(msg)
    steps_per_sample = round(sample_period / dt)
    if steps_per_sample < 1 or abs(steps_per_sample * dt - sample_period) > 1e-9:
        msg = f'sample_period: must be a whole number of {dt} s steps, got {sample_period} s'
        raise ValueError(msg)
    steps = np.array([d.steps for d in drives], dtype=np.int64)
    n_samples = int(steps.max()) // steps_per_sample + 1
    states = np.stack([np.asarray(d.initial_state, dtype=np.float64) for d in drives])
    servos = np.stack([np.asarray(d.initial_servos, dtype=np.float64) for d in drives])
    samples = np.full((n, n_samples, dyn.N_STATE), np.nan)
    accelerations = np.full((n, n_samples, 6), np.nan)
    forces = np.full((n, n_samples, 3), np.nan)
    with _threads(_threads_for(n)):
        _advance_driven(states, servos, np.ascontiguousarray(prms), np.ascontiguousarray(limits),
                        np.stack([d.dofs.mask for d in drives]), np.array([d.initial_weight for d in drives]),
                        _padded([d.tail_steps for d in drives], 0, np.int64),
                        _padded([d.tail_setpoints for d in drives], 6, np.float64),
                        np.array([len(d.tail_steps) for d in drives], dtype=np.int64),
                        _padded([d.fin_steps for d in drives], 0, np.int64),
                        _padded([d.fin_setpoints for d in drives], 4, np.float64),
                        np.array([len(d.fin_steps) for d in drives], dtype=np.int64),
                        _padded([d.weight_steps for d in drives], 0, np.int64),
                        _padded([d.weights for d in drives], 0, np.float64),
                        np.array([len(d.weight_steps) for d in drives], dtype=np.int64),
                        np.asarray(point, dtype=np.float64), dt, steps, steps_per_sample, samples, accelerations,
                        forces)
    t = np.arange(n_samples, dtype=np.float64) * sample_period
    return DrivenRuns(t=t, x=samples, nu_dot=accelerations, specific_force=forces)
