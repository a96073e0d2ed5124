"""The firmware's failsafes, stale setpoints and the reef through the real graph.

Each test starts its own processes (sim_node, the controllers it needs, a stand-in
command source) on a DDS domain of this module's own, over loopback, and kills
what it started. Free-running tests lock the simulator to the controllers
(lockstep) or run it alone; the stale-setpoint test is paced to the wall clock,
as the issue describes it.
"""

from __future__ import annotations

import math
import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from shark_backend import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from shark_description.parameters import SharkParameters
from shark_sim.contact import hull_points
from shark_sim.launcher import NODES, Graph, NodeProcess
from shark_sim.model.dynamics import R_zyx
from shark_sim.terrain import TerrainSpec, load_terrain
from tests.integration.probe import ROSOUT_QOS, Probe, stamp_s, start_node, stop_node, write_params

pytestmark = pytest.mark.slow

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
SIM = (NODES[0],)
# From 3-4 m the surfacing configuration (tail at 1 Hz, fins up, weight aft) climbs at 0.2-0.3 m/s once the
# weight is aft (6.5 s of travel): the batch model takes 38 s from 10 m; 30 s of sim time leaves margin.
SURFACE_WITHIN_S = 30.0


def params_file(path: Path, sim: dict[str, object], gait: dict[str, object] | None = None) -> Path:
    """write_params' file with these sim_node and gait_node overrides."""
    write_params(path, **sim)
    document = yaml.safe_load(path.read_text(encoding='utf-8'))
    document['/**/gait_node']['ros__parameters'].update(gait or {})
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


@pytest.fixture
def domain(dds_env: dict[str, str]) -> dict[str, str]:
    return {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 10)}


@pytest.fixture
def probe(domain: dict[str, str]) -> Iterator[Probe]:
    probe = Probe(int(domain['ROS_DOMAIN_ID']))
    probe.watch('/rosout', 'rcl_interfaces/msg/Log', ROSOUT_QOS)
    probe.watch('odom', 'nav_msgs/msg/Odometry')
    probe.watch('failsafe/status', 'shark_interfaces/msg/FailsafeStatus', LATCHED)
    probe.watch('sim/collisions', 'std_msgs/msg/UInt32', LATCHED)
    probe.watch('battery/state', 'sensor_msgs/msg/BatteryState')
    probe.watch('depth/pose', 'geometry_msgs/msg/PoseWithCovarianceStamped', qos_profile_sensor_data)
    yield probe
    probe.close()


def sim_said(probe: Probe, text: str) -> list[str]:
    return [m.msg for _, m in probe.samples['/rosout'] if m.name.endswith('sim_node') and text in m.msg]


def sim_now(probe: Probe) -> float:
    return stamp_s(probe.samples['odom'][-1][1]) if probe.samples['odom'] else 0.0


def states(probe: Probe) -> list[tuple[float, int, int]]:
    return [(stamp_s(m), int(m.state), int(m.causes)) for _, m in probe.samples['failsafe/status']]


def surfaced(probe: Probe) -> Callable[[], bool]:
    return lambda: any(state == 2 for _, state, _ in states(probe))


def run_graph(nodes: tuple[NodeProcess, ...], path: Path, free_run: bool, env: dict[str, str],
              body: Callable[[Graph], None]) -> None:
    graph = Graph(nodes, path, free_run, env)
    try:
        body(graph)
    finally:
        codes = graph.stop()
    assert set(codes.values()) <= {0, -signal.SIGKILL}, codes


def check_surfacing(probe: Probe, cause: int, report: str, triggered_after: float) -> float:
    """The failsafe went NORMAL, SURFACING, SURFACED once each, for ``cause``, said once; the trigger time."""
    probe.spin_until(surfaced(probe), 20 * SURFACE_WITHIN_S, 'the shark at the surface')
    probe.spin_for(0.5)
    sequence = states(probe)
    assert [state for _, state, _ in sequence] == [0, 1, 2], sequence
    assert sequence[1][2] == cause
    trigger, done = sequence[1][0], sequence[2][0]
    assert trigger >= triggered_after
    assert done - trigger <= SURFACE_WITHIN_S, f'surfaced {done - trigger:.1f} s after the trigger'
    assert len(sim_said(probe, report)) == 1, sim_said(probe, 'failsafe')
    assert len(sim_said(probe, 'at the surface')) == 1
    # The depth meter read 0.3 m; the truth is within its zeroing offset (10 mbar: 10 cm, 1 sigma) of that.
    depth = -probe.samples['odom'][-1][1].pose.pose.position.z
    assert depth < 0.3 + 0.2, 'at the surface'
    return trigger


def test_a_dead_command_source_brings_the_shark_up(domain: dict[str, str], probe: Probe, tmp_path: Path) -> None:
    path = params_file(tmp_path / 'p.yaml', {'initial_depth': 3.0, 'command_timeout': 1.0})
    commander: subprocess.Popen[str] | None = None

    def body(graph: Graph) -> None:
        nonlocal commander
        commander = start_node('tests.integration.commander', domain, '-p', 'use_sim_time:=true',
                               '-p', 'frequency:=1.0', '-p', 'pectoral_fin_angle:=0.1')
        probe.spin_until(lambda: sim_now(probe) > 6.0, 120.0, '6 s of sim time with commands')
        assert [state for _, state, _ in states(probe)] == [0], 'commands flowing: no failsafe'
        commander.send_signal(signal.SIGKILL)
        commander.wait(10)
        killed = sim_now(probe)
        trigger = check_surfacing(probe, 1, 'no command', killed)
        # The last command left at most 0.1 s before the kill; the watchdog checks at 20 Hz.
        assert trigger - killed <= 1.0 + 0.1 + 0.05 + 0.1

    try:
        run_graph(NODES, path, True, domain, body)
    finally:
        if commander is not None:
            stop_node(commander)


def test_the_depth_limit_brings_the_shark_up(domain: dict[str, str], probe: Probe, tmp_path: Path) -> None:
    # gait_node dives on its own parameters (1 Hz, fins 20 deg down) and keeps sending them throughout.
    path = params_file(tmp_path / 'p.yaml', {'initial_depth': 3.0, 'depth_limit': 4.0},
                       {'enable': True, 'frequency': 1.0, 'pectoral_fin_angle': math.radians(20.0)})

    def body(_graph: Graph) -> None:
        check_surfacing(probe, 2, 'beyond the depth limit', 0.0)
        deepest = max(-m.pose.pose.position.z for _, m in probe.samples['odom'])
        assert 4.0 < deepest < 4.6, 'reached the limit, then turned back'

    run_graph(NODES, path, True, domain, body)


def test_a_low_battery_brings_the_shark_up_with_no_controller_running(domain: dict[str, str], probe: Probe,
                                                                        tmp_path: Path,
                                                                        params: SharkParameters) -> None:
    # A 2 mA h pack at 30 %: at the electronics' 2 W it crosses 20 % within a few seconds.
    path = params_file(tmp_path / 'p.yaml', {'initial_depth': 3.0, 'real_time': False, 'max_real_time_factor': 5.0,
                                             'battery_capacity': 0.002, 'battery_initial_charge': 0.3})

    def body(_graph: Graph) -> None:
        check_surfacing(probe, 4, 'battery at', 0.0)
        battery = [m for _, m in probe.samples['battery/state']]
        stamps = np.array([stamp_s(m) for m in battery])
        # At 1 Hz of sim time: the first right after the first step, each then one second on.
        assert stamps[0] < 0.01
        assert np.allclose(np.diff(stamps[1:]), 1.0, atol=1e-6)
        charge = np.array([m.percentage for m in battery])
        assert np.all(np.diff(charge) <= 0.0)
        assert battery[0].capacity == pytest.approx(0.002)
        assert battery[0].power_supply_technology == 3  # LIPO
        assert all(m.current < 0.0 for m in battery[1:]), 'discharging: negative current'
        # Each reading is the pack's curve at its charge less the sag of its current.
        pack = params.battery
        for m in battery:
            resting = pack.cells * np.interp(m.percentage, np.linspace(0.0, 1.0, len(pack.cell_ocv)), pack.cell_ocv)
            assert m.voltage == pytest.approx(resting + pack.cells * pack.cell_resistance * m.current, abs=1e-4)

    run_graph(SIM, path, False, domain, body)


def test_a_killed_gait_node_leaves_the_joints_where_it_left_them(domain: dict[str, str], probe: Probe,
                                                                  tmp_path: Path, params: SharkParameters) -> None:
    path = params_file(tmp_path / 'p.yaml', {'initial_depth': 3.0},
                       {'enable': True, 'frequency': 1.0})
    probe.watch('tail/setpoint', 'sensor_msgs/msg/JointState')
    probe.watch('joint_states', 'sensor_msgs/msg/JointState')

    def body(graph: Graph) -> None:
        probe.spin_until(lambda: len(probe.samples['tail/setpoint']) > 100, 60.0, '2 s of strokes')
        graph.processes['gait_node'].send_signal(signal.SIGKILL)
        graph.processes['gait_node'].wait(10)
        probe.spin_for(2.5)
        last = np.array(probe.samples['tail/setpoint'][-1][1].position)
        after = [(t, np.array(m.position[:3])) for t, m in probe.samples['joint_states']
                 if t > probe.samples['tail/setpoint'][-1][0] + 1.0]
        assert len(after) > 20
        held = np.array([q for _, q in after])
        # One servo frame of the last setpoint's rate (joint 3 at 1 Hz: 29 deg x 2 pi x 1 Hz x 20 ms = 3.7 deg)
        # plus the frame in flight when the process died.
        assert np.degrees(np.abs(held - last).max()) < 8.0
        assert np.degrees(np.ptp(held, axis=0).max()) < 0.05, 'still'
        assert np.abs(held).max() < params.joint_servo.angle_limit - math.radians(10.0), 'nowhere near the stop'
        assert len(sim_said(probe, 'tail/setpoint: none since')) == 1

    run_graph(NODES, path, False, domain, body)


def _hull_clearance(odom: list[Any], terrain: TerrainSpec, params: SharkParameters) -> float:
    """The least height (m) of any hull point above the seabed over the run, from ground-truth odometry."""
    hmap = load_terrain(terrain)
    points = hull_points(params)
    least = math.inf
    for m in odom:
        q = m.pose.pose.orientation
        roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (q.w * q.y - q.z * q.x))))
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        # ENU/FLU to NED/FRD: roll stays, pitch and the z axis flip, heading from north.
        rot = R_zyx(roll, -pitch, math.pi / 2 - yaw)
        p = m.pose.pose.position
        world = np.array([p.y, p.x, -p.z]) + points @ rot.T
        least = min(least, float(np.min(hmap.depth_ned(world[:, 0], world[:, 1]) - world[:, 2])))
    return least


def test_the_shark_does_not_pass_through_the_reef(domain: dict[str, str], probe: Probe, tmp_path: Path,
                                                  params: SharkParameters) -> None:
    # A coral head 3 m high and 4 m across, 6 m ahead on an 8 m bottom (a grid file, elevation up, north-up);
    # the shark cruises at 1.2 Hz at 6 m: its keel is 1 m below the head's top.
    axis = np.arange(-80, 81) * 0.25
    north, east = np.meshgrid(axis, axis, indexing='ij')
    head = 3.0 * np.clip(1.0 - ((north - 6.0)**2 + east**2) / 4.0, 0.0, None)**0.6
    np.save(tmp_path / 'head.npy', -(8.0 - head)[::-1, :])
    spec = TerrainSpec.from_parameter(str(tmp_path / 'head.npy'), resolution=0.25)
    path = params_file(tmp_path / 'p.yaml', {'initial_depth': 6.0, 'terrain': spec.file, 'terrain_resolution': 0.25},
                       {'enable': True, 'frequency': 1.2})
    probe.watch('sim/terrain', 'std_msgs/msg/String', LATCHED)

    def body(_graph: Graph) -> None:
        probe.spin_until(lambda: sim_now(probe) > 15.0, 300.0, '15 s of sim time')
        counts = [int(m.data) for _, m in probe.samples['sim/collisions']]
        assert counts[-1] >= 1, 'it met the head'
        assert len(sim_said(probe, 'with the seabed')) == counts[-1], 'each collision said once'
        assert _hull_clearance([m for _, m in probe.samples['odom']], spec, params) >= -1e-4
        carried = TerrainSpec.from_json(probe.samples['sim/terrain'][-1][1].data)
        np.testing.assert_array_equal(load_terrain(carried).depth, load_terrain(spec).depth)

    run_graph(NODES, path, True, domain, body)
