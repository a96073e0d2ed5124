"""Reproducible free runs: the same seed and commands give the same bytes on every topic the simulator publishes.

Runs the main job's mission (shortened with the mission's ``duration_scale``) twice
through ``shark-launch --mission --free-run --record``, the second time with the
nodes started in the reverse order and a busy loop taking a core, and compares the
two bags topic by topic: the same messages, byte for byte, in the same order.
Everything goes through the launcher and the bags, so it runs under rclpy too.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import yaml
from rosbags.rosbag2 import Reader

from shark_sim.launcher import default_params_file
from shark_sim.mission import DEFAULT_MISSION
from shark_types import typestore
from tests.integration.probe import stop_node

pytestmark = pytest.mark.slow

SIM_TOPICS = ('/imu/data', '/imu/mag', '/depth/pressure', '/depth/pose', '/altimeter/range', '/joint_states', '/odom',
              '/tf', '/tf_static', '/clock')
SCALE = 0.2  # of each phase's duration: 18 s of phases after the 3 s start delay
START_DELAY = 3.0  # the mission's default, s
# The launcher stops the graph once the mission is over, at a time that differs between runs: compare what
# was measured until shortly before the end (sensor samples go out a few ms after they are stamped).
CUTOFF_S = START_DELAY + SCALE * sum(p.duration for p in DEFAULT_MISSION) - 0.5


@pytest.fixture
def params_file(tmp_path: Path) -> Path:
    document = yaml.safe_load(default_params_file().read_text(encoding='utf-8'))
    document['/**/mission_node'] = {'ros__parameters': {'duration_scale': SCALE}}
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


@contextmanager
def busy_core() -> Iterator[None]:
    """A process spinning on one core for the duration."""
    spinner = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    try:
        yield
    finally:
        spinner.kill()
        spinner.wait()


def run_mission(env: dict[str, str], params: Path, bag: Path, *extra: str) -> str:
    """The mission, free-running and recorded into ``bag``; the launcher's output."""
    launcher = subprocess.Popen([sys.executable, '-m', 'shark_sim.launcher', '--mission', '--free-run',
                                 '--record', str(bag), '--params-file', str(params), '--timeout', '240', *extra],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out, _ = launcher.communicate(timeout=300)
    finally:
        if launcher.poll() is None:  # timed out, or the test was interrupted: SIGINT stops its nodes too
            stop_node(launcher)
    assert launcher.returncode == 0, out
    assert 'mission summary' in out, out
    return out


def _sim_time(topic: str, msg: Any) -> float:
    if topic == '/clock':
        stamp = msg.clock
    elif topic in ('/tf', '/tf_static'):
        stamp = msg.transforms[0].header.stamp
    else:
        stamp = msg.header.stamp
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def sim_messages(bag: Path) -> dict[str, list[bytes]]:
    """Per simulator topic, the raw CDR payloads stamped before the cutoff, in the order recorded."""
    store = typestore()
    found: dict[str, list[bytes]] = {topic: [] for topic in SIM_TOPICS}
    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic in found]
        for connection, _, raw in reader.messages(connections=wanted):
            if _sim_time(connection.topic, store.deserialize_cdr(raw, connection.msgtype)) < CUTOFF_S:
                found[connection.topic].append(bytes(raw))
    return found


def first_difference(a: list[bytes], b: list[bytes]) -> str:
    for index, (x, y) in enumerate(zip(a, b, strict=False)):
        if x != y:
            return f'message {index} differs'
    return f'counts {len(a)} and {len(b)}'


def test_two_runs_of_the_mission_publish_the_same_bytes(dds_env: dict[str, str], params_file: Path,
                                                         tmp_path: Path) -> None:
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 11)}
    first_out = run_mission(env, params_file, tmp_path / 'first')
    with busy_core():
        second_out = run_mission({**env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 12)}, params_file,
                                 tmp_path / 'second', '--reverse-start')
    first, second = sim_messages(tmp_path / 'first'), sim_messages(tmp_path / 'second')
    for topic in SIM_TOPICS:
        assert first[topic], f'{topic}: nothing recorded\n{first_out}'
    differing = {topic: first_difference(first[topic], second[topic]) for topic in SIM_TOPICS
                 if first[topic] != second[topic]}
    assert not differing, f'{differing}\n--- first run\n{first_out}\n--- second run\n{second_out}'
