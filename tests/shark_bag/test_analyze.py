"""shark-analyze on a synthetic bag with known answers: a steady descending turn."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from shark_bag.analyze import analyze, main, terrain_window
from shark_bag.bag import create_bag, qos_dict
from shark_description.parameters import SharkParameters
from shark_sim.terrain import TerrainSpec, load_terrain
from shark_types import ros2_msgdef, type_hash
from tests.shark_bag import build

SPEED, RADIUS, DESCENT, FREQUENCY = 0.6, 8.0, 0.05, 1.0  # m/s, m, m/s, Hz


def write_turn(folder: Path, params: SharkParameters, duration: float = 60.0) -> None:
    bag = create_bag(folder)
    topics = {}
    for name, typename in (('/odom', 'nav_msgs/msg/Odometry'), ('/imu/data', 'sensor_msgs/msg/Imu'),
                           ('/depth/pressure', 'sensor_msgs/msg/FluidPressure'),
                           ('/gait/command', 'shark_interfaces/msg/GaitCommand')):
        topics[name] = (bag.add_topic(name, typename, ros2_msgdef(typename), type_hash(typename),
                                      [qos_dict(True, False, 10)]), typename)

    def put(name: str, msg: object, t: float) -> None:
        record, typename = topics[name]
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), round((t % 1) * 1e9)  # type: ignore[attr-defined]
        ns = 10**18 + round(t * 1e9)
        bag.write(record, build.serialize(msg, typename), ns, ns)

    command = build.new('shark_interfaces/msg/GaitCommand')
    command.frequency, command.enable, command.offset = FREQUENCY, True, math.radians(8)
    put('/gait/command', command, 0.0)
    rate = SPEED / RADIUS  # rad/s, turning left (positive about ENU up)
    env = params.environment
    for k in range(int(duration * 50)):
        t = k / 50
        heading = rate * t
        wobble = 0.03 * math.sin(2 * math.pi * FREQUENCY * t)  # sway at the gait frequency
        odom = build.new('nav_msgs/msg/Odometry')
        odom.pose.pose.position.x = (RADIUS + wobble) * math.cos(heading - math.pi / 2)
        odom.pose.pose.position.y = RADIUS + (RADIUS + wobble) * math.sin(heading - math.pi / 2)
        odom.pose.pose.position.z = -5.0 - DESCENT * t
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(heading / 2), math.cos(heading / 2)
        odom.twist.twist.linear.x = SPEED
        odom.twist.twist.angular.z = rate
        put('/odom', odom, t)
        imu = build.new('sensor_msgs/msg/Imu')
        imu.orientation.z, imu.orientation.w = math.sin(heading / 2), math.cos(heading / 2)
        imu.angular_velocity.z = rate
        put('/imu/data', imu, t)
        if k % 5 == 0:
            pressure = build.new('sensor_msgs/msg/FluidPressure')
            pressure.fluid_pressure = env.surface_pressure + env.rho * env.g * (5.0 + DESCENT * t)
            put('/depth/pressure', pressure, t)
    bag.close()


def test_metrics_from_ground_truth_and_sensors(tmp_path: Path, params: SharkParameters) -> None:
    write_turn(tmp_path / 'turn', params)
    (segment,) = analyze(tmp_path / 'turn', params)['segments']
    truth, sensors = segment['ground_truth'], segment['sensors']
    rate = math.degrees(SPEED / RADIUS)
    assert truth['mean_speed_m_s'] == pytest.approx(SPEED)
    assert truth['yaw_rate_deg_s'] == pytest.approx(rate)
    assert truth['turning_radius_m'] == pytest.approx(RADIUS, abs=0.05)
    assert truth['diving_velocity_m_s'] == pytest.approx(DESCENT)
    assert sensors['diving_velocity_m_s'] == pytest.approx(DESCENT)
    assert sensors['turn_rate_deg_s'] == pytest.approx(rate)
    assert sensors['heading_rate_deg_s'] == pytest.approx(rate, rel=1e-6)
    assert segment['command']['offset_deg'] == pytest.approx(8.0)


def test_command_line_writes_json_and_plots(tmp_path: Path, params: SharkParameters) -> None:
    for name, duration in (('a', 40.0), ('b', 50.0)):
        write_turn(tmp_path / name, params, duration)
    assert main([str(tmp_path / 'a'), str(tmp_path / 'b'), '--out', str(tmp_path / 'out')]) == 0
    document = json.loads((tmp_path / 'out' / 'analysis.json').read_text())
    assert len(document['bags']) == 2
    for name in ('a.png', 'b.png'):
        assert (tmp_path / 'out' / name).read_bytes()[:4] == b'\x89PNG'
    assert np.isfinite(document['bags'][0]['segments'][0]['ground_truth']['turning_radius_m'])


def test_unreadable_bag_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / 'empty').mkdir()
    assert main([str(tmp_path / 'empty'), '--out', str(tmp_path / 'out')]) == 2
    assert 'cannot read the bag' in capsys.readouterr().err


def test_the_terrain_collisions_failsafe_and_battery_come_from_the_bag(tmp_path: Path, params: SharkParameters) -> None:
    # A straight run over a seeded reef, with the simulator's latched terrain spec and its counters.
    bag = create_bag(tmp_path / 'reef2')
    spec = TerrainSpec(seed=4)
    records = {}
    for name, typename in (('/odom', 'nav_msgs/msg/Odometry'), ('/sim/terrain', 'std_msgs/msg/String'),
                           ('/sim/collisions', 'std_msgs/msg/UInt32'),
                           ('/failsafe/status', 'shark_interfaces/msg/FailsafeStatus'),
                           ('/battery/state', 'sensor_msgs/msg/BatteryState')):
        records[name] = (bag.add_topic(name, typename, ros2_msgdef(typename), type_hash(typename),
                                       [qos_dict(True, name != '/odom', 1)]), typename)

    def put(name: str, msg: object, t: float) -> None:
        record, typename = records[name]
        if hasattr(msg, 'header'):
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), round((t % 1) * 1e9)
        ns = 10**18 + round(t * 1e9)
        bag.write(record, build.serialize(msg, typename), ns, ns)

    text = build.new('std_msgs/msg/String')
    text.data = spec.to_json()
    put('/sim/terrain', text, 0.0)
    for t in range(21):
        odom = build.new('nav_msgs/msg/Odometry')
        odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z = 0.5 * t, 0.2 * t, -3.0
        put('/odom', odom, float(t))
        state = build.new('sensor_msgs/msg/BatteryState')
        state.voltage, state.current, state.charge = 16.0, -0.5, 5.2 - 0.5 * t / 3600.0
        put('/battery/state', state, float(t))
    for count in (1, 2):
        total = build.new('std_msgs/msg/UInt32')
        total.data = count
        put('/sim/collisions', total, 5.0 * count)
    status = build.new('shark_interfaces/msg/FailsafeStatus')
    status.state, status.causes, status.reason = 1, 4, 'failsafe: battery low'
    put('/failsafe/status', status, 12.0)
    bag.close()
    result = analyze(tmp_path / 'reef2', params)
    assert result['collisions'] == 2
    assert result['failsafe'] == [{'stamp_s': 12.0, 'state': 1, 'causes': 4, 'reason': 'failsafe: battery low'}]
    assert result['battery']['energy_used_j'] == pytest.approx(16.0 * 0.5 * 20.0)
    assert result['battery']['charge_used_ah'] == pytest.approx(0.5 * 20.0 / 3600.0, abs=1e-6)  # float32 charge
    assert TerrainSpec(**{**result['terrain'], 'kind': spec.kind}) == spec
    assert main([str(tmp_path / 'reef2'), '--out', str(tmp_path / 'out')]) == 0
    assert (tmp_path / 'out' / 'reef2_terrain.png').read_bytes()[:4] == b'\x89PNG'
    # The drawn seabed is the simulator's: the same spec rebuilds the same map.
    hmap, east, north, grid = terrain_window(spec, result['_data'].position)
    assert grid[0, 0] == pytest.approx(float(load_terrain(spec).depth_enu(east[0], north[0])))
    assert east[0] == pytest.approx(-10.0)
    assert north[-1] >= 4.0 + 10.0 - hmap.resolution
    # A bag without a terrain (a recording of another simulator) gets no terrain plot.
    write_turn(tmp_path / 'turn', params, 20.0)
    assert main([str(tmp_path / 'turn'), '--out', str(tmp_path / 'out')]) == 0
    assert not (tmp_path / 'out' / 'turn_terrain.png').exists()
