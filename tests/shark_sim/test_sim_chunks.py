"""The simulation's compiled chunks publish exactly what stepping one step at a time published."""

from __future__ import annotations

import math

import numpy as np

from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.model.vehicle import divergence
from shark_sim.simulation import Simulation, SimulationConfig, Topic


class StepByStep(Simulation):
    """The simulator's loop before chunks: one servo step, one vehicle step, then the due outputs, every step."""

    def advance(self, steps: int) -> None:
        self._publish_due(self._vehicle.state)
        for _ in range(steps):
            self._servos = servo.servo_step(self._servos, self._servo_limits, self._dt)
            tail = self._servos[servo.TAIL]
            kin = np.concatenate([tail[:, servo.S_ANGLE], tail[:, servo.S_RATE], tail[:, servo.S_ACCELERATION]])
            x = self._vehicle.step(kin, self._servos[servo.FINS, servo.S_ANGLE], self._weight, self._dt)
            self._steps += 1
            self.diverged = divergence(x)
            if self.diverged is not None:
                return
            self._publish_due(x)


def _setpoint(count: int, t: float, amplitude: float) -> tuple[np.ndarray, np.ndarray]:
    phase = 2 * math.pi * t
    return (np.array([amplitude * math.sin(phase + i) for i in range(count)]),
            np.array([amplitude * 2 * math.pi * math.cos(phase + i) for i in range(count)]))


def _run(params: SharkParameters, kind: type[Simulation]) -> list[tuple[Topic, int, bytes]]:
    published: list[tuple[Topic, int, bytes]] = []
    sim = kind(params, SimulationConfig(seed=11, initial_depth=3.0),
               lambda topic, payload: published.append((topic, sim.steps, payload)))
    for tick in range(300):  # 3 s in 10 ms ticks: setpoints every other tick (the servo frame), the weight moving
        t = tick * 0.01
        if tick % 2 == 0:
            sim.set_setpoint(servo.TAIL, *_setpoint(3, t, 0.3))
            sim.set_setpoint(servo.FINS, *_setpoint(2, t, 0.2))
        if tick % 3 == 0:
            sim.set_weight(0.01 * math.sin(t))
        sim.advance(10)
    assert sim.diverged is None
    return published


def test_chunks_publish_the_same_bytes_as_single_steps(params: SharkParameters) -> None:
    reference = _run(params, StepByStep)
    chunked = _run(params, Simulation)
    assert {topic for topic, _, _ in reference} == set(Topic)
    assert len(chunked) == len(reference)
    for i, (want, got) in enumerate(zip(reference, chunked, strict=True)):
        assert got == want, f'message {i} ({want[0]} at step {want[1]}) differs'


def test_ground_truth_starts_at_t_0_and_stays_on_its_grid(params: SharkParameters) -> None:
    from shark_types import typestore

    store = typestore()
    stamps: list[int] = []
    sim = Simulation(params, SimulationConfig(joint_state_rate=50.0), lambda topic, payload: stamps.append(
        store.deserialize_cdr(payload, 'nav_msgs/msg/Odometry').header.stamp.nanosec) if topic is Topic.ODOMETRY
        else None)
    for _ in range(60):
        sim.advance(1000)
    assert stamps[0] == 0, 'the state at t = 0 is published'
    assert len(stamps) == 60 * 50 + 1
    assert all(stamp % 20_000_000 == 0 for stamp in stamps), 'every stamp on the 20 ms grid'
