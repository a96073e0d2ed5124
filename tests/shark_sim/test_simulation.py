"""The simulation's firmware and environment: battery drain, failsafe drive, stale setpoints, the seabed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_control import gait
from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.battery import N_SERVOS, supply_power, tail_joint_torques
from shark_sim.failsafe import Cause, FailsafeConfig, Mode
from shark_sim.simulation import Simulation, SimulationConfig, Topic
from shark_sim.terrain import TerrainKind, TerrainSpec

FRAME = 20  # steps of 1 ms per servo frame


def beat(params: SharkParameters, sim: Simulation, frequency: float, seconds: float, fin: float = 0.0,
         state: np.ndarray | None = None) -> np.ndarray:
    """Drive the simulation as gait_node does, a setpoint each servo frame, from gait ``state``; the state after."""
    law = gait.law_vector(params.gait, params.joint_servo)
    state = np.zeros(gait.N_GAIT_STATE) if state is None else state
    for _ in range(round(seconds / (FRAME * 1e-3))):
        state, kin = gait.gait_update(state, np.array([frequency, 0.0, 1.0]), law, FRAME * 1e-3)
        sim.set_setpoint(servo.TAIL, kin[:3], kin[3:6])
        sim.set_setpoint(servo.FINS, np.full(2, fin), np.zeros(2))
        sim.advance(FRAME)
    return state


def test_the_battery_pays_for_the_electronics_at_rest_and_the_tail_at_work(params: SharkParameters) -> None:
    resting = Simulation(params, SimulationConfig(initial_depth=5.0), lambda topic, payload: None)
    resting.advance(10_000)
    idle = supply_power(params.electrical, 0.0, stepper_moving=False)
    # Drawn once a servo frame for the frame ahead, from the first step on: 501 frames in 10 s.
    assert resting.pack.energy_used == pytest.approx(idle * 501 * FRAME * 1e-3, rel=1e-9)
    # At 1.2 Hz the servos follow the gait law; the power is what its kinematics demand, averaged over the beat.
    swimming = Simulation(params, SimulationConfig(initial_depth=5.0), lambda topic, payload: None)
    phase = beat(params, swimming, 1.2, 5.0)  # past the start-up transient
    before = swimming.pack.energy_used
    beat(params, swimming, 1.2, 5.0, state=phase)
    law = gait.law_vector(params.gait, params.joint_servo)
    state, demand = np.zeros(gait.N_GAIT_STATE), []
    for _ in range(2000):  # 200 Hz over 10 s: 166 samples a beat
        state, kin = gait.gait_update(state, np.array([1.2, 0.0, 1.0]), law, 5e-3)
        torques = tail_joint_torques(params, params.tail.link_length, kin)
        demand.append(supply_power(params.electrical, float(np.abs(torques * kin[3:6]).sum()), stepper_moving=False))
    assert (swimming.pack.energy_used - before) / 5.0 == pytest.approx(np.mean(demand), rel=0.1)
    assert (swimming.pack.energy_used - before) / 5.0 > 2 * (params.electrical.base_load
                                                                + N_SERVOS * params.electrical.servo_idle)


def test_a_low_battery_surfaces_the_shark_by_itself(params: SharkParameters) -> None:
    said: list[str] = []
    published: list[tuple[Topic, float]] = []
    config = SimulationConfig(initial_depth=2.0, battery_capacity=7.2, battery_initial_fraction=0.25,
                              failsafe=FailsafeConfig(low_fraction=0.2))
    sim = Simulation(params, config, lambda topic, payload: published.append((topic, sim.sim_time)), notify=said.append)
    beat(params, sim, 1.0, 3.0, fin=math.radians(10.0))  # the controller's last word: dive gently
    assert sim.monitor.mode is Mode.SURFACING
    assert sim.monitor.causes == Cause.LOW_BATTERY
    # The controllers keep sending their setpoints; the firmware ignores them and climbs.
    for _ in range(40):
        beat(params, sim, 1.0, 1.0, fin=math.radians(10.0))
        if sim.monitor.mode is Mode.SURFACED:
            break
    assert sim.monitor.mode is Mode.SURFACED, f'still at {sim.state[2]:.2f} m after 40 s'
    # The depth meter said 0.3 m; the truth is within its zeroing offset (10 mbar, 10 cm, 1 sigma) of that.
    env = params.environment
    assert sim.state[2] < FailsafeConfig().surfaced_depth + 2 * params.depth_sensor.bias / (env.rho * env.g)
    assert sim.servos[servo.FINS, servo.S_TARGET] == pytest.approx(np.full(2, FailsafeConfig().fin_angle))
    assert sim.weight == pytest.approx(FailsafeConfig().weight_position, abs=1e-5)
    assert [text for text in said if 'battery at' in text] == [said[0]]
    assert sum('at the surface' in text for text in said) == 1
    assert [topic for topic, _ in published].count(Topic.FAILSAFE) == 2  # to SURFACING, to SURFACED


def test_setpoints_that_stop_are_said_once_and_the_joints_hold(params: SharkParameters) -> None:
    said: list[str] = []
    sim = Simulation(params, SimulationConfig(initial_depth=5.0, setpoint_timeout=0.5), lambda topic, payload: None,
                     notify=said.append)
    beat(params, sim, 1.2, 2.01)  # ends mid-stroke
    last = sim.servos[servo.TAIL, servo.S_TARGET].copy()
    sim.advance(5000)
    assert sum('tail/setpoint: none since' in text for text in said) == 1
    assert sum('fins/setpoint: none since' in text for text in said) == 1
    np.testing.assert_allclose(sim.servos[servo.TAIL, servo.S_ANGLE], last, atol=1e-6)
    beat(params, sim, 1.2, 0.1)
    assert sum('arrive again' in text for text in said) == 2


def test_the_reef_is_the_seabed_and_a_collision_is_said_once(params: SharkParameters) -> None:
    said: list[str] = []
    counts: list[Topic] = []
    spec = TerrainSpec(kind=TerrainKind.FLAT, seabed_depth=6.0)
    sim = Simulation(params, SimulationConfig(initial_depth=5.5, terrain=spec),
                     lambda topic, payload: counts.append(topic), notify=said.append)
    beat(params, sim, 1.0, 10.0, fin=math.radians(25.0))  # dives into a flat bottom 0.5 m below
    keel = sim.state[2] + params.rigid_body.hull_width / 2.0
    assert keel <= 6.0 + 1e-5
    assert keel > 6.0 - 0.05, 'resting on the bottom'
    assert sim.contacts.collisions == 1
    assert sum('with the seabed' in text for text in said) == 1
    assert counts.count(Topic.COLLISIONS) == 1
    assert sim.terrain == spec
