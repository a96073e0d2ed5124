"""Batch simulation: thousands of gait-driven sharks stepped at once.

Each vehicle runs the gait law of shark_control and the dynamics of
shark_sim.model.dynamics, the same compiled functions the nodes use; the loop over
vehicles runs in parallel threads and the loop over steps stays in compiled code.

A case's joints either follow the gait law exactly (the paper's kinematic tail, used
for the reproduction) or go the way they go in the node graph: the gait law sampled
once per servo frame into setpoints, which the simulator's servo model follows.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from shark_control import gait
from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import DofSet, pack

FloatArray = NDArray[np.float64]
Progress = Callable[[float], None]


class Actuation(Enum):
    """How the commanded gait reaches the joints and fins."""

    KINEMATIC = 'kinematic'  # joints and fins take the gait law's values at every step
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
        actuation: Kinematic joints (the paper's model) or the graph's servo path.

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


@njit(parallel=True, cache=True, nogil=True, error_model='numpy')
def _advance(states: np.ndarray, gait_states: np.ndarray, servos: np.ndarray, prm: np.ndarray,
             commands: np.ndarray, law: np.ndarray, fins: np.ndarray, x_w: np.ndarray, mask: np.ndarray,
             servo_limits: np.ndarray, frame: np.ndarray, first_step: int, dt: float,
             n_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run ``n_steps`` of gait plus dynamics for every vehicle; returns new arrays.

    ``servos`` (N, 5, 5) is each vehicle's servo bank (tail joints, then fins) and
    ``frame`` (N,) its steps per setpoint frame, 0 for kinematic joints; frames fall
    on global steps ``first_step + k`` that are multiples of ``frame``.
    """
    new_states = states.copy()
    new_gait = gait_states.copy()
    new_servos = servos.copy()
    for i in prange(states.shape[0]):
        x = states[i].copy()
        g = gait_states[i].copy()
        bank = servos[i].copy()
        m = frame[i]
        for k in range(n_steps):
            if m == 0:
                g, kin = gait.gait_update(g, commands[i], law, dt)
                surfaces = fins[i]
            else:
                if (first_step + k) % m == 0:
                    # As the gait node does each frame: advance the law over the frame, send position and rate.
                    g, setpoint = gait.gait_update(g, commands[i], law, m * dt)
                    bank[:3, servo.S_TARGET] = setpoint[:3]
                    bank[:3, servo.S_TARGET_RATE] = setpoint[3:6]
                    bank[3:, servo.S_TARGET] = fins[i]
                    bank[3:, servo.S_TARGET_RATE] = 0.0
                bank = servo.servo_step(bank, servo_limits, dt)
                kin = np.concatenate((bank[:3, servo.S_ANGLE], bank[:3, servo.S_RATE],
                                      bank[:3, servo.S_ACCELERATION]))
                surfaces = bank[3:, servo.S_ANGLE].copy()
            x = dyn.rk4_step(x, prm[i], kin, surfaces, x_w[i], mask[i], dt)
        new_states[i] = x
        new_gait[i] = g
        new_servos[i] = bank
    return new_states, new_gait, new_servos


def simulate(params: SharkParameters, cases: Sequence[Case], duration: float, dt: float = 1e-3,
             sample_period: float = 0.02, progress: Progress | None = None) -> Trajectories:
    """Simulate every case from rest for ``duration`` s with RK4 steps of ``dt`` s.

    Args:
        params: The robot's parameter set.
        cases: The runs; each starts at rest, level, at its initial depth.
        duration: Simulated time, s.
        dt: Integration step, s.
        sample_period: Recording interval, s (a whole number of steps).
        progress: Called with the completed fraction after each sample.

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
    frame = np.array([frame_steps if case.actuation is Actuation.SERVO else 0 for case in cases], dtype=np.int64)
    servo_limits = np.vstack([servo.limits(params.joint_servo, 3), servo.limits(params.fin_servo, 2)])
    n = len(cases)
    prm = np.stack([pack(params, case.link_length) for case in cases])
    commands = np.array([[case.frequency, case.offset, 1.0] for case in cases])
    fins = np.array([[case.fin_angle, case.fin_angle] for case in cases])
    x_w = np.array([case.weight_position for case in cases])
    mask = np.stack([case.dofs.mask for case in cases])
    law = gait.law_vector(params.gait, params.joint_servo)

    states = np.zeros((n, dyn.N_STATE))
    states[:, 2] = [case.initial_depth for case in cases]
    gait_states = np.zeros((n, gait.N_GAIT_STATE))
    servos = np.tile(servo.at_rest(5), (n, 1, 1))
    samples = np.empty((n, n_samples + 1, dyn.N_STATE))
    samples[:, 0] = states
    for k in range(1, n_samples + 1):
        states, gait_states, servos = _advance(states, gait_states, servos, prm, commands, law, fins, x_w, mask,
                                               servo_limits, frame, (k - 1) * steps_per_sample, dt,
                                               steps_per_sample)
        samples[:, k] = states
        if progress is not None:
            progress(k / n_samples)
    t = np.arange(n_samples + 1, dtype=np.float64) * sample_period
    return Trajectories(t=t, x=samples, cases=tuple(cases))
