"""The graph paced to the wall clock: rates, sensors at rest, bad input, clean shutdown.

Nodes are separate processes started by the launcher's Graph on a DDS domain of
this run's own, over loopback; this test is the subscriber.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from shark_backend import qos_profile_sensor_data
from shark_control.commands import COMMAND_QOS
from shark_description.parameters import SharkParameters
from shark_sim.launcher import NODES, Graph
from tests.integration.probe import ROSOUT_QOS, Probe, stamp_s, write_params

pytestmark = pytest.mark.slow

SENSOR_TOPICS = {  # topic: (type, the part whose rate in the robot parameters it has)
    'imu/data': ('sensor_msgs/msg/Imu', 'imu'),
    'imu/mag': ('sensor_msgs/msg/MagneticField', 'imu'),
    'depth/pressure': ('sensor_msgs/msg/FluidPressure', 'depth'),
    'depth/pose': ('geometry_msgs/msg/PoseWithCovarianceStamped', 'depth'),
    'altimeter/range': ('sensor_msgs/msg/Range', 'altimeter'),
}
OTHER_TOPICS = {
    'joint_states': ('sensor_msgs/msg/JointState', 'ground_truth'),
    'odom': ('nav_msgs/msg/Odometry', 'ground_truth'),
    '/tf': ('tf2_msgs/msg/TFMessage', 'ground_truth'),
    'tail/setpoint': ('sensor_msgs/msg/JointState', 'joint_servo'),
    'fins/setpoint': ('sensor_msgs/msg/JointState', 'fin_servo'),
    'barycenter/state': ('shark_interfaces/msg/BarycenterState', 'barycenter'),
}
GROUND_TRUTH_RATE = 50.0  # sim_node's joint_state_rate in write_params' file


def rate_of(params: SharkParameters, part: str) -> float:
    return {'imu': params.imu.rate, 'depth': params.depth_sensor.rate, 'altimeter': params.altimeter.rate,
            'ground_truth': GROUND_TRUTH_RATE, 'joint_servo': params.joint_servo.update_rate,
            'fin_servo': params.fin_servo.update_rate, 'barycenter': params.barycenter.update_rate}[part]


@pytest.fixture(scope='module')
def paced(dds_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Graph, Probe]]:
    domain = int(dds_env['ROS_DOMAIN_ID'])
    env = dict(dds_env)
    graph = Graph(NODES, write_params(tmp_path_factory.mktemp('paced') / 'params.yaml'), False, env)
    probe = None
    try:  # from the first process on: a failing set-up must still end what it started
        probe = Probe(domain)
        for topic, (typename, _) in SENSOR_TOPICS.items():
            probe.watch(topic, typename, qos_profile_sensor_data)
        for topic, (typename, _) in OTHER_TOPICS.items():
            probe.watch(topic, typename, 10)
        probe.watch('/rosout', 'rcl_interfaces/msg/Log', ROSOUT_QOS)
        probe.spin_until(lambda: len(probe.samples['odom']) > 10 and len(probe.samples['barycenter/state']) > 10,
                         60.0, 'the graph to publish')

        def settled() -> bool:
            state = probe.samples['barycenter/state'][-1][1]
            return bool(state.homed and not state.moving)

        # Homing runs the weight to its aft switch (nose up) and back; let the pitch settle after.
        probe.spin_until(settled, 60.0, 'the weight to home and return')
        probe.spin_for(8.0)
        yield graph, probe
    finally:
        if probe is not None:
            probe.close()
        graph.stop()


def test_rates_match_their_parameters(paced: tuple[Graph, Probe], params: SharkParameters) -> None:
    _, probe = paced
    probe.samples.clear()
    start = time.monotonic()
    probe.spin_for(5.0)
    elapsed = time.monotonic() - start
    expected = {t: rate_of(params, s) for t, (_, s) in SENSOR_TOPICS.items()}
    expected |= {t: rate_of(params, s) for t, (_, s) in OTHER_TOPICS.items()}
    for topic, rate in expected.items():
        measured = len(probe.samples[topic]) / elapsed
        rates = {t: round(len(probe.samples[t]) / elapsed, 1) for t in expected}
        assert measured == pytest.approx(rate, rel=0.10), (topic, rates)


def test_imu_at_rest_reads_gravity_up(paced: tuple[Graph, Probe], params: SharkParameters) -> None:
    _, probe = paced
    probe.samples['imu/data'].clear()
    probe.spin_for(2.0)
    acc = np.array([[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z]
                    for _, m in probe.samples['imu/data']])
    assert len(acc) > 150
    # Up is +z in FLU; the bound is four times the residual bias (1 sigma 0.05 m/s^2).
    np.testing.assert_allclose(acc.mean(axis=0), [0.0, 0.0, params.environment.g], atol=0.2)
    noise = acc.std(axis=0)
    density = params.imu.accel_noise_density * math.sqrt(params.imu.rate / 2)
    assert np.all(noise < 3 * max(density, params.imu.accel_resolution))
    frames = {m.header.frame_id for _, m in probe.samples['imu/data']}
    assert frames == {'imu_link'}


def test_depth_matches_pressure(paced: tuple[Graph, Probe], params: SharkParameters) -> None:
    _, probe = paced
    probe.spin_for(1.0)
    env = params.environment
    pressures = {stamp_s(m): m.fluid_pressure for _, m in probe.samples['depth/pressure']}
    poses = {stamp_s(m): -m.pose.pose.position.z for _, m in probe.samples['depth/pose']}
    shared = sorted(set(pressures) & set(poses))
    assert len(shared) > 10
    for stamp in shared:
        assert poses[stamp] == pytest.approx((pressures[stamp] - env.surface_pressure) / (env.rho * env.g), abs=1e-9)
    # At rest at 10 m, within the sensor's residual offset (10 mbar, about 0.1 m).
    assert np.mean([poses[s] for s in shared]) == pytest.approx(10.0, abs=0.35)


def test_altimeter_sees_the_seabed(paced: tuple[Graph, Probe], params: SharkParameters) -> None:
    _, probe = paced
    ranges = np.array([m.range for _, m in probe.samples['altimeter/range']])
    echoes = ranges[np.isfinite(ranges)]
    # Seabed at 30 m, sonar 0.12 m below the CG at 10 m: 19.88 m.
    assert np.median(echoes) == pytest.approx(30.0 - 10.0 - params.altimeter.z, abs=0.3)
    msg = probe.samples['altimeter/range'][-1][1]
    assert msg.radiation_type == 0
    assert msg.header.frame_id == 'altimeter_link'


def test_bad_commands_are_rejected_and_the_nodes_live_on(paced: tuple[Graph, Probe]) -> None:
    graph, probe = paced
    probe.samples['/rosout'].clear()
    bad = [
        ('gait/command', 'shark_interfaces/msg/GaitCommand', {'frequency': 1.5, 'enable': True},
         'frequency 1.5 Hz outside [0, 1.2] Hz'),
        ('gait/command', 'shark_interfaces/msg/GaitCommand', {'frequency': -0.1, 'enable': True},
         'frequency -0.1 Hz outside'),
        ('gait/command', 'shark_interfaces/msg/GaitCommand', {'frequency': 0.5, 'offset': math.nan, 'enable': True},
         'offset is nan'),
        ('gait/command', 'shark_interfaces/msg/GaitCommand', {'offset': 0.3, 'enable': True},
         'offset 0.3 rad beyond +-0.2094 rad (+-12 deg)'),
        ('gait/command', 'shark_interfaces/msg/GaitCommand', {'pectoral_fin_angle': 0.7},
         'pectoral_fin_angle 0.7 rad beyond +-0.5236 rad (+-30 deg)'),
        ('barycenter/command', 'shark_interfaces/msg/BarycenterCommand', {'position': 0.1},
         'position 0.1 m outside the travel +-0.04 m'),
        ('barycenter/command', 'shark_interfaces/msg/BarycenterCommand', {'position': math.inf},
         'position inf m outside the travel'),
    ]
    for topic, typename, fields, _ in bad:
        probe.publish(topic, typename, COMMAND_QOS, **fields)
    texts = lambda: [m.msg for _, m in probe.samples['/rosout']]  # noqa: E731
    for _, _, _, expected in bad:
        probe.spin_until(lambda e=expected: any(e in t for t in texts()), 10.0, f'a log line with {expected!r}')
    probe.samples['tail/setpoint'].clear()
    probe.spin_for(1.0)
    assert not graph.poll(), 'no node exited'
    # The last valid command (gait disabled, offset 0) still holds: the tail stays straight.
    assert len(probe.samples['tail/setpoint']) > 30
    assert all(not any(m.position) for _, m in probe.samples['tail/setpoint'])


def test_sigint_stops_every_node_cleanly(paced: tuple[Graph, Probe]) -> None:
    graph, _ = paced
    start = time.monotonic()
    codes = graph.stop()
    assert codes == {'sim_node': 0, 'gait_node': 0, 'barycenter_node': 0}
    assert time.monotonic() - start < 5.0


def test_environment_isolated(dds_env: dict[str, str]) -> None:
    # The graph tests run on loopback in a domain of their own.
    assert 'lo' in Path(dds_env['CYCLONEDDS_URI'].removeprefix('file://')).read_text(encoding='utf-8')
    assert os.environ['ROS_DOMAIN_ID'] == dds_env['ROS_DOMAIN_ID']
