"""shark-launch's command lines: one process per node, or the robot's three nodes as one, each with its own rules."""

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
    scoped_rules,
)


def _rules(command: list[str]) -> list[str]:
    """A command line's ``-p`` rules, in order."""
    return [command[i + 1] for i, arg in enumerate(command) if arg == '-p']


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
    composed = graph_commands(nodes, params_file, True, one_process=True)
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
    robot = dict(graph_commands(nodes, params_file, free_run, one_process=True))['robot']
    assert _files(robot) == [params_file], 'the shared file, which each node reads its own section of'
    for node in ('sim_node', 'gait_node', 'barycenter_node'):
        assert _files(separate[node]) == [params_file]
        mine = [rule.split(':', 1)[1] for rule in _rules(robot) if rule.split(':', 1)[0] == node]
        assert mine == _rules(separate[node]), node
    assert all(rule.split(':', 1)[0] in separate for rule in _rules(robot)), 'every rule scoped to one node'
    if free_run:
        # Only sim_node free-runs; only the controllers follow /clock.
        assert _rules(robot) == ['sim_node:real_time:=false', 'sim_node:lockstep:=true',
                                 'sim_node:command_timeout:=2.0', 'gait_node:use_sim_time:=true',
                                 'barycenter_node:use_sim_time:=true']


def test_only_parameter_rules_can_share_a_process() -> None:
    remapped = NodeProcess('sim_node', 'shark_sim.sim_node', ('-r', 'imu/data:=imu'))
    with pytest.raises(ValueError, match=r'sim_node: -r imu/data:=imu: only -p'):
        scoped_rules([remapped], True)
