"""sim_node in-process: sensor latency, divergence, start-up-only parameters."""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shark_description.parameters import SharkParameters, default_parameter_file, load_parameters
from shark_sim.model.vehicle import MAX_PITCH, MAX_SPEED, divergence
from shark_sim.simulation import Simulation, SimulationConfig, Topic
from shark_types import typestore
from tests.integration.probe import stamp_s


def test_divergence_names_what_broke() -> None:
    x = np.zeros(12)
    assert divergence(x) is None
    x[4] = MAX_PITCH + 0.01
    assert 'pitch' in (divergence(x) or '')
    x = np.zeros(12)
    x[6] = MAX_SPEED + 1.0
    assert divergence(x) == 'speed 11.00 m/s beyond 10 m/s'
    x = np.zeros(12)
    x[11] = math.nan
    assert divergence(x) == 'the state is not finite'


@pytest.fixture
def sim(ros_init: Callable[..., None]) -> Iterator[Any]:
    from shark_sim.sim_node import SimNode

    ros_init('-p', 'real_time:=false')
    node = SimNode()
    yield node
    node.destroy_node()


def test_sensors_publish_after_their_latency(sim: Any, params: SharkParameters) -> None:
    published: dict[str, list[tuple[float, float]]] = {'imu': [], 'pressure': [], 'range': []}
    store = typestore()
    for key, topic, typename in (('imu', Topic.IMU, 'sensor_msgs/msg/Imu'),
                                 ('pressure', Topic.FLUID_PRESSURE, 'sensor_msgs/msg/FluidPressure'),
                                 ('range', Topic.RANGE, 'sensor_msgs/msg/Range')):
        publisher = sim._topic_publishers[topic]
        publisher.publish = lambda raw, key=key, typename=typename: published[key].append(
            (sim.sim_time, stamp_s(store.deserialize_cdr(raw, typename))))
    for _ in range(50):
        sim._tick()
    for key, latency in (('imu', params.imu.latency), ('pressure', params.depth_sensor.latency),
                         ('range', params.altimeter.latency)):
        assert published[key], key
        for released, stamp in published[key]:
            assert released - stamp == pytest.approx(latency, abs=1.5e-3), key


def test_divergence_stops_stepping_and_publishing(sim: Any, params: SharkParameters) -> None:
    state = np.zeros(12)
    state[2], state[6] = 5.0, 12.0  # far faster than the shark can swim
    sim._simulation = Simulation(params, SimulationConfig(), sim._emit, state=state)
    count: list[Any] = []
    sim._topic_publishers[Topic.ODOMETRY].publish = count.append
    sim._tick()
    sim._tick()
    assert (sim._simulation.diverged or '').endswith('m/s beyond 10 m/s')
    assert sim._simulation.steps == 0, 'a start beyond the physical is not stepped'
    assert not count
    state[6] = 0.0
    state[4], state[10] = MAX_PITCH - 0.01, 2.0  # pitching up past the limit within a few steps
    sim._simulation = Simulation(params, SimulationConfig(), sim._emit, state=state)
    sim._tick()
    assert (sim._simulation.diverged or '').startswith('pitch')
    assert 0 < sim._simulation.steps < 10
    assert len(count) == 1, 'the state at t = 0 went out, nothing from the step that diverged'
    steps = sim._simulation.steps
    sim._tick()
    assert (sim._simulation.steps, len(count)) == (steps, 1), 'nothing after the divergence'


def test_start_up_parameters_are_refused_at_run_time(sim: Any) -> None:
    from shark_backend import Parameter

    (result,) = sim.set_parameters([Parameter('rate_hz', value=500.0)])
    assert not result.successful
    assert 'read at start-up only' in result.reason
    (result,) = sim.set_parameters([Parameter('rate_hz', value=50.0)])
    assert not result.successful
    assert result.reason == 'Parameter rate_hz out of range Min: 100.0, Max: 10000.0, value: 50.0'


def _setpoint(names: tuple[str, ...], stamp: float) -> Any:
    from shark_backend import message

    msg = message('sensor_msgs/msg/JointState')()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), round(stamp % 1 * 1e9)
    msg.name = list(names)
    msg.position = [0.0] * len(names)
    msg.velocity = [0.0] * len(names)
    return msg


def _weight_state(stamp: float) -> Any:
    from shark_backend import message

    msg = message('shark_interfaces/msg/BarycenterState')()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), round(stamp % 1 * 1e9)
    return msg


def _watch_until(sim: Any, done: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + 10.0
    while not done():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        sim._lockstep_watchdog()
        time.sleep(0.01)


def test_lockstep_holds_at_0_for_the_graph_then_each_frame_until_its_inputs_come(
        ros_init: Callable[..., None], params: SharkParameters, tmp_path: Path) -> None:
    from shark_backend import Node, message
    from shark_sim.sim_node import FIN_JOINTS, TAIL_JOINTS, SimNode

    # A barycenter device reporting twice a servo frame, so the node holds at inputs of two periods.
    packaged = default_parameter_file().read_text(encoding='utf-8')
    robot = tmp_path / 'robot.yaml'
    robot.write_text(re.sub(r'(barycenter:\n(?:  .*\n)*?  update_rate: \{value: )[0-9.]+',
                            lambda m: f'{m.group(1)}{2 * params.joint_servo.update_rate}', packaged), encoding='utf-8')
    frame = 1.0 / params.joint_servo.update_rate
    weight_period = 1.0 / load_parameters(robot).barycenter.update_rate
    assert weight_period == pytest.approx(frame / 2)
    ros_init('-p', 'real_time:=false', '-p', 'lockstep:=true', '-p', 'lockstep_timeout:=0.05',
             '-p', f'robot_parameters:={robot}')
    sim = SimNode()
    controller = None
    try:
        for _ in range(5):
            sim._tick()
        assert sim.sim_time == 0.0, 'no publishers of its inputs yet: held at t = 0'
        assert sim._step_timer.is_canceled(), 'held, the step timer is off: spinning idles'
        time.sleep(0.06)
        sim._lockstep_watchdog()
        sim._tick()
        assert sim.sim_time == 0.0, 'the timeout does not apply to an incomplete graph'
        controller = Node('controller')
        for topic, typename in (('tail/setpoint', 'sensor_msgs/msg/JointState'),
                                ('fins/setpoint', 'sensor_msgs/msg/JointState'),
                                ('barycenter/state', 'shark_interfaces/msg/BarycenterState')):
            controller.create_publisher(message(typename), topic, 10)
        _watch_until(sim, lambda: not sim._step_timer.is_canceled(), 'the graph to be complete')
        for _ in range(20):
            sim._tick()
        assert sim.sim_time == pytest.approx(weight_period), 'held at the next barycenter state'
        sim._on_weight(_weight_state(weight_period))
        assert not sim._step_timer.is_canceled()
        for _ in range(20):
            sim._tick()
        assert sim.sim_time == pytest.approx(frame), 'held at the next servo frame'
        sim._on_tail(_setpoint(TAIL_JOINTS, frame))
        sim._on_fins(_setpoint(FIN_JOINTS, frame))
        assert sim._step_timer.is_canceled(), 'the weight of that frame is still missing'
        sim._on_weight(_weight_state(frame))
        assert not sim._step_timer.is_canceled()
        for _ in range(20):
            sim._tick()
        assert sim.sim_time == pytest.approx(frame + weight_period)
        sim._lockstep_watchdog()
        assert sim._step_timer.is_canceled(), 'within the timeout it keeps waiting'
        time.sleep(0.06)
        sim._lockstep_watchdog()
        assert not sim._step_timer.is_canceled()
        sim._tick()
        assert sim.sim_time > frame + weight_period, 'past the timeout it runs on without the controllers'
    finally:
        if controller is not None:
            controller.destroy_node()
        sim.destroy_node()


def test_robot_parameters_take_an_overlay(ros_init: Callable[..., None], tmp_path: Any,
                                          params: SharkParameters) -> None:
    import yaml

    from shark_description.parameters import default_parameter_file
    from shark_sim.sim_node import SimNode

    overlay = tmp_path / 'fit.yaml'
    overlay.write_text(yaml.safe_dump({'provenance': {'tool': 'test'}, 'damping': {'N_r': {
        'value': -12.0, 'unit': 'kg m^2/s', 'source': 'identified'}}}), encoding='utf-8')
    ros_init('-p', 'real_time:=false', '-p', f'robot_parameters:={default_parameter_file()}:{overlay}')
    node = SimNode()
    try:
        assert node._params.damping.N_r == -12.0
        assert node._params.damping.Y_v == params.damping.Y_v
    finally:
        node.destroy_node()
