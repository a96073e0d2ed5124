"""Reproducible free runs: the same seed and commands give the same bytes on every topic the simulator publishes.

Runs the main job's mission (shortened with the mission's ``duration_scale``) twice
through ``shark-launch --mission --free-run --record``, the second time with the
nodes started in the reverse order, the robot's three nodes as one process
(``--one-process``, as the main job runs them) and a busy loop taking a core, and
compares the two bags topic by topic: the same messages, byte for byte, in the same
order. Then
the same for a short survey (``--survey``), where the commands come from the
autopilot in closed loop on the sensors, so the simulator holds at its ticks too.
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
              '/tf', '/tf_static', '/clock', '/battery/state', '/failsafe/status', '/sim/collisions', '/sim/terrain')
SCALE = 0.2  # of each phase's duration: 18 s of phases after the 3 s start delay
START_DELAY = 3.0  # the mission's default, s
# The launcher stops the graph once the mission is over, at a time that differs between runs: compare what
# was measured until shortly before the end (sensor samples go out a few ms after they are stamped).
CUTOFF_S = START_DELAY + SCALE * sum(p.duration for p in DEFAULT_MISSION) - 0.5
# Two lanes of 10 m with 20 m run-ins at 1 m/s: about 90 s of sim time, its first turn by 40 s.
SHORT_SURVEY = {'lanes': 2, 'leg_length': 10.0, 'run_in': 20.0}
SURVEY_CUTOFF_S = 60.0


@pytest.fixture
def params_file(tmp_path: Path) -> Path:
    document = yaml.safe_load(default_params_file().read_text(encoding='utf-8'))
    document['/**/mission_node'] = {'ros__parameters': {'duration_scale': SCALE}}
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


@pytest.fixture
def survey_params(tmp_path: Path) -> Path:
    document = yaml.safe_load(default_params_file().read_text(encoding='utf-8'))
    document['/**/survey_node'] = {'ros__parameters': SHORT_SURVEY}
    path = tmp_path / 'survey.yaml'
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


def run_graph(what: str, env: dict[str, str], params: Path, bag: Path, *extra: str) -> str:
    """``shark-launch --mission`` or ``--survey`` (``what``), free-running and recorded into ``bag``; its output."""
    launcher = subprocess.Popen([sys.executable, '-m', 'shark_sim.launcher', f'--{what}', '--free-run',
                                 '--record', str(bag), '--params-file', str(params), '--timeout', '240', *extra],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out, _ = launcher.communicate(timeout=300)
    finally:
        if launcher.poll() is None:  # timed out, or the test was interrupted: SIGINT stops its nodes too
            stop_node(launcher)
    assert launcher.returncode == 0, out
    assert f'{what} summary' in out, out
    return out


def _sim_time(topic: str, msg: Any) -> float:
    """The sim time (s) a message stands for; 0 for one with no stamp (the collision count), kept whatever the end."""
    if topic == '/clock':
        stamp = msg.clock
    elif topic in ('/tf', '/tf_static'):
        stamp = msg.transforms[0].header.stamp
    elif hasattr(msg, 'header'):
        stamp = msg.header.stamp
    else:
        return 0.0
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def sim_messages(bag: Path, cutoff: float) -> dict[str, list[bytes]]:
    """Per simulator topic, the raw CDR payloads stamped before ``cutoff`` (s), in the order recorded."""
    store = typestore()
    found: dict[str, list[bytes]] = {topic: [] for topic in SIM_TOPICS}
    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic in found]
        for connection, _, raw in reader.messages(connections=wanted):
            if _sim_time(connection.topic, store.deserialize_cdr(raw, connection.msgtype)) < cutoff:
                found[connection.topic].append(bytes(raw))
    return found


def first_difference(a: list[bytes], b: list[bytes]) -> str:
    for index, (x, y) in enumerate(zip(a, b, strict=False)):
        if x != y:
            return f'message {index} differs'
    return f'counts {len(a)} and {len(b)}'


def assert_same_runs(what: str, dds_env: dict[str, str], params: Path, tmp_path: Path, cutoff: float) -> None:
    """Two runs of ``what``, the second reversed, loaded and the robot one process, publish the same bytes before
    ``cutoff`` (s)."""
    env = {**dds_env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 11)}
    first_out = run_graph(what, env, params, tmp_path / 'first')
    with busy_core():
        second_out = run_graph(what, {**env, 'ROS_DOMAIN_ID': str(int(dds_env['ROS_DOMAIN_ID']) + 12)}, params,
                               tmp_path / 'second', '--reverse-start', '--one-process')
    first, second = sim_messages(tmp_path / 'first', cutoff), sim_messages(tmp_path / 'second', cutoff)
    for topic in SIM_TOPICS:
        assert first[topic], f'{topic}: nothing recorded\n{first_out}'
    differing = {topic: first_difference(first[topic], second[topic]) for topic in SIM_TOPICS
                 if first[topic] != second[topic]}
    assert not differing, f'{differing}\n--- first run\n{first_out}\n--- second run\n{second_out}'


def test_two_runs_of_the_mission_publish_the_same_bytes(dds_env: dict[str, str], params_file: Path,
                                                         tmp_path: Path) -> None:
    assert_same_runs('mission', dds_env, params_file, tmp_path, CUTOFF_S)


def test_two_runs_of_a_survey_on_the_autopilot_publish_the_same_bytes(dds_env: dict[str, str], survey_params: Path,
                                                                      tmp_path: Path) -> None:
    assert_same_runs('survey', dds_env, survey_params, tmp_path, SURVEY_CUTOFF_S)
