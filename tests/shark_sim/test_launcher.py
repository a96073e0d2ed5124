"""shark-launch's command lines: one process per node, or the robot's three nodes as one process."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from shark_sim.launcher import (
    MISSION,
    NODES,
    RECORDER,
    NodeProcess,
    default_params_file,
    graph_commands,
    parameter_sections,
)


def _rules(command: list[str]) -> dict[str, object]:
    """A one-node command line's ``-p name:=value`` rules, their values read as YAML (as rcl reads them)."""
    pairs = [command[i + 1].split(':=', 1) for i, arg in enumerate(command) if arg == '-p']
    return {name: yaml.safe_load(value) for name, value in pairs}


def _files(command: list[str]) -> list[Path]:
    return [Path(command[i + 1]) for i, arg in enumerate(command) if arg == '--params-file']


@pytest.fixture
def params_file(tmp_path: Path) -> Path:
    path = tmp_path / 'shark.yaml'
    path.write_text(yaml.safe_dump({'sim_node': {'ros__parameters': {'seed': 7}},
                                    'gait_node': {'ros__parameters': {'frequency': 1.2}}}), encoding='utf-8')
    return path


def test_one_process_runs_the_robots_nodes_where_the_first_would_start(params_file: Path, tmp_path: Path) -> None:
    recorder = NodeProcess(RECORDER, 'shark_bag.recorder', sim_time=False)
    nodes = [recorder, *NODES, MISSION]
    separate = graph_commands(nodes, params_file, True)
    assert [name for name, _ in separate] == [RECORDER, 'sim_node', 'gait_node', 'barycenter_node', 'mission_node']
    composed = graph_commands(nodes, params_file, True, tmp_path / 'robot.yaml')
    assert [name for name, _ in composed] == [RECORDER, 'robot', 'mission_node']
    assert composed[1][1][1:3] == ['-m', 'shark_sim.robot']
    assert dict(composed)[RECORDER] == dict(separate)[RECORDER]
    assert dict(composed)['mission_node'] == dict(separate)['mission_node']


@pytest.mark.parametrize('packaged', [False, True], ids=['small file', 'config/shark.yaml'])
@pytest.mark.parametrize('free_run', [True, False])
def test_each_node_of_the_one_process_reads_what_it_would_read_alone(params_file: Path, tmp_path: Path,
                                                                      free_run: bool, packaged: bool) -> None:
    params_file = default_params_file() if packaged else params_file
    nodes = [replace(NODES[0], extra=('-p', 'command_timeout:=2.0')), *NODES[1:]]
    separate = dict(graph_commands(nodes, params_file, free_run))
    robot = dict(graph_commands(nodes, params_file, free_run, tmp_path / 'robot.yaml'))['robot']
    assert '-p' not in robot, 'a -p rule would reach all three nodes'
    shared, own = _files(robot)
    assert shared == params_file, 'the shared file first, as each node had it'
    sections = yaml.safe_load(own.read_text(encoding='utf-8'))
    assert set(sections) == {'sim_node', 'gait_node', 'barycenter_node'}
    for node in sections:
        assert _files(separate[node]) == [params_file]
        assert sections[node] == {'ros__parameters': _rules(separate[node])}, node
    if free_run:
        # Only sim_node free-runs; only the controllers follow /clock.
        assert sections['sim_node']['ros__parameters'] == {'real_time': False, 'lockstep': True,
                                                           'command_timeout': 2.0}
        assert sections['gait_node']['ros__parameters'] == {'use_sim_time': True}


def test_only_parameter_rules_can_share_a_process() -> None:
    remapped = NodeProcess('sim_node', 'shark_sim.sim_node', ('-r', 'imu/data:=imu'))
    with pytest.raises(ValueError, match=r'sim_node: -r imu/data:=imu: only -p'):
        parameter_sections([remapped], True)
