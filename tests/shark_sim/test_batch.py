"""The batch runner: one vehicle of a batch equals the same case run alone; servo actuation is the graph's."""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest

from shark_control import gait
from shark_description.parameters import SharkParameters
from shark_sim import batch, servo
from shark_sim.batch import Actuation, Case, Leg, simulate, simulate_legs
from shark_sim.model.vehicle import DofSet, Vehicle


def test_cases_are_independent(params: SharkParameters) -> None:
    cases = [Case('a', 1.0, math.radians(6)), Case('b', 0.4, 0.0, math.radians(20), DofSet.FROZEN_ROLL_PITCH),
             Case('c', 1.2, link_length=0.2)]
    together = simulate(params, cases, duration=2.0)
    alone = simulate(params, cases[1:2], duration=2.0)
    np.testing.assert_array_equal(together.x[1], alone.x[0])
    assert together.index('c') == 2
    assert together.t[-1] == pytest.approx(2.0)


def test_cases_alike_but_for_their_names_get_the_same_trajectory(params: SharkParameters) -> None:
    # The batch runs such a case once and copies its row; each name keeps its own row, in order.
    dive = Case('dive', 0.8, 0.0, math.radians(15), DofSet.FROZEN_ROLL_PITCH)
    cases = [dive, Case('turn', 0.6, math.radians(8)), dataclasses.replace(dive, name='dive again')]
    traj = simulate(params, cases, duration=2.0)
    alone = simulate(params, cases[1:2], duration=2.0)
    assert [c.name for c in traj.cases] == ['dive', 'turn', 'dive again']
    np.testing.assert_array_equal(traj.x[0], traj.x[2])
    np.testing.assert_array_equal(traj.x[1], alone.x[0])
    assert traj.x[0, -1, 2] > traj.x[0, 0, 2]  # the dive's own trajectory: it sinks
    traj.x[0, -1, 2] = 0.0
    assert traj.x[2, -1, 2] != 0.0  # rows of their own, not views of one


def test_kernel_threads_are_no_more_than_the_runs(params: SharkParameters, monkeypatch: pytest.MonkeyPatch) -> None:
    # A thread with no run only waits at each call's end (spinning, under OpenMP); the caller's count comes back.
    teams: list[int] = []
    advance = batch._advance

    def counted(*args: object) -> None:
        teams.append(numba.get_num_threads())
        advance(*args)

    monkeypatch.setattr(batch, '_advance', counted)
    before = numba.get_num_threads()
    simulate(params, [Case('a', 1.0)], duration=0.2)
    simulate_legs(params, [Leg(0.1, enable=False), Leg(0.2, 1.0, weight_position=0.01)], 1.0)
    alone = set(teams)
    teams.clear()
    two = simulate(params, [Case('a', 1.0), Case('b', 0.5)], duration=0.2)
    assert alone == {1}
    assert set(teams) == {min(2, before)}
    assert numba.get_num_threads() == before
    np.testing.assert_array_equal(two.x[1], simulate(params, [Case('b', 0.5)], duration=0.2).x[0])


def test_longer_links_swim_faster(params: SharkParameters) -> None:
    cases = [Case('short', 1.0, dofs=DofSet.HORIZONTAL, link_length=0.10),
             Case('long', 1.0, dofs=DofSet.HORIZONTAL, link_length=0.16)]
    traj = simulate(params, cases, duration=10.0)
    assert traj.x[1, -1, 6] > traj.x[0, -1, 6] > 0.3


def test_progress_is_reported(params: SharkParameters) -> None:
    seen: list[float] = []
    simulate(params, [Case('a', 1.0)], duration=0.2, sample_period=0.02, progress=seen.append)
    assert seen[-1] == 1.0
    assert seen == sorted(seen)
    assert len(seen) == 10


@pytest.mark.parametrize(('kwargs', 'message'), [
    ({'dt': 0.0}, r'^dt: must be a positive'),
    ({'sample_period': 0.0015}, r'^sample_period: must be a whole number'),
])
def test_bad_settings_are_named(params: SharkParameters, kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        simulate(params, [Case('a', 1.0)], duration=1.0, **kwargs)


def test_empty_batch(params: SharkParameters) -> None:
    with pytest.raises(ValueError, match=r'^cases: empty batch'):
        simulate(params, [], duration=1.0)


def test_servo_actuation_is_the_graphs_path(params: SharkParameters) -> None:
    """Frame by frame, what the gait node sends and the simulator node does with it, by hand."""
    case = Case('turn', 1.0, math.radians(8), math.radians(20), actuation=Actuation.SERVO, initial_depth=5.0)
    traj = simulate(params, [case], duration=2.0, sample_period=0.02)
    law = gait.law_vector(params.gait, params.joint_servo)
    limits = np.vstack([servo.limits(params.joint_servo, 3), servo.limits(params.fin_servo, 2)])
    bank = servo.at_rest(5)
    vehicle = Vehicle(params, state=np.array([0, 0, 5.0, *np.zeros(9)]))
    state = np.zeros(gait.N_GAIT_STATE)
    frame = round(1.0 / (params.joint_servo.update_rate * 1e-3))
    for k in range(2000):
        if k % frame == 0:
            state, setpoint = gait.gait_update(state, np.array([1.0, math.radians(8), 1.0]), law, frame * 1e-3)
            bank = servo.with_setpoint(bank, slice(0, 3), setpoint[:3], setpoint[3:6])
            bank = servo.with_setpoint(bank, slice(3, 5), np.full(2, math.radians(20)), np.zeros(2))
        bank = servo.servo_step(bank, limits, 1e-3)
        kin = np.concatenate([bank[:3, servo.S_ANGLE], bank[:3, servo.S_RATE], bank[:3, servo.S_ACCELERATION]])
        vehicle.step(kin, bank[3:, servo.S_ANGLE], 0.0, 1e-3)
    np.testing.assert_allclose(traj.x[0, -1], vehicle.state, rtol=1e-12, atol=1e-12)


def test_a_fast_servo_fed_every_step_is_a_kinematic_joint(params: SharkParameters) -> None:
    fast = dataclasses.replace(params, joint_servo=dataclasses.replace(
        params.joint_servo, update_rate=1000.0, time_constant=1e-3), fin_servo=dataclasses.replace(
        params.fin_servo, update_rate=1000.0, time_constant=1e-3))
    cases = [Case(a.value, 1.0, math.radians(8), actuation=a) for a in Actuation]
    traj = simulate(fast, cases, duration=30.0)  # steady: the start differs (servos slew to the first setpoint)
    kinematic, servoed = traj.x[0, -250:], traj.x[1, -250:]  # the last 5 s: 5 whole periods
    speed = [float(np.mean(np.hypot(x[:, 6], x[:, 7]))) for x in (kinematic, servoed)]
    yaw_rate = [float(np.mean(x[:, 11])) for x in (kinematic, servoed)]
    assert speed[1] == pytest.approx(speed[0], rel=3e-3)
    assert yaw_rate[1] == pytest.approx(yaw_rate[0], rel=1e-2)


def test_servo_frames_must_be_whole_steps(params: SharkParameters) -> None:
    odd = dataclasses.replace(params, joint_servo=dataclasses.replace(params.joint_servo, update_rate=30.0))
    with pytest.raises(ValueError, match=r'^joint_servo.update_rate: a servo frame'):
        simulate(odd, [Case('a', 1.0, actuation=Actuation.SERVO)], duration=1.0)
    simulate(odd, [Case('a', 1.0)], duration=0.1)  # kinematic joints take no frames
