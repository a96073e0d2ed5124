"""shark.launch.py's recorder follows free_run: ``ros2 bag record --use-sim-time`` when the graph runs on /clock.

ROS's launch is not installable here, so the file runs against stand-ins that keep each
action's arguments and evaluate its condition the way launch does: LaunchConfiguration
reads the argument, PythonExpression evaluates the joined text, IfCondition is true for
'true' or '1' (any case).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

import pytest
import yaml

from shark_control.autopilot import UPDATE_RATE

LAUNCH_FILE = Path(__file__).resolve().parents[2] / 'src' / 'shark_sim' / 'launch' / 'shark.launch.py'
RECORD = ['ros2', 'bag', 'record', '-s', 'mcap', '-a']


class Action:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


class ExecuteProcess(Action):
    pass


class LaunchConfiguration:
    def __init__(self, name: str) -> None:
        self.name = name

    def value(self, arguments: dict[str, str]) -> str:
        return arguments[self.name]


class PythonExpression:
    def __init__(self, parts: list[Any]) -> None:
        self.parts = parts

    def value(self, arguments: dict[str, str]) -> str:
        text = ''.join(p if isinstance(p, str) else p.value(arguments) for p in self.parts)
        return str(eval(text))  # launch's PythonExpression evaluates the joined text too


class IfCondition:
    def __init__(self, expression: LaunchConfiguration | PythonExpression) -> None:
        self.expression = expression

    def holds(self, arguments: dict[str, str]) -> bool:
        return self.expression.value(arguments).lower() in ('true', '1')


class UnlessCondition(IfCondition):
    def holds(self, arguments: dict[str, str]) -> bool:
        return not super().holds(arguments)


class OpaqueFunction(Action):
    def perform(self, arguments: dict[str, str]) -> list[Any]:
        """What launch runs: the function, with a context holding the launch arguments."""
        context = SimpleNamespace(launch_configurations=arguments)
        return list(self.kwargs['function'](context, *self.kwargs.get('args', ())))


def perform_substitutions(context: Any, substitutions: list[Any]) -> str:
    return ''.join(s if isinstance(s, str) else s.value(context.launch_configurations) for s in substitutions)


def stand_ins() -> dict[str, ModuleType]:
    modules = {name: ModuleType(name) for name in (
        'ament_index_python', 'ament_index_python.packages', 'launch', 'launch.actions', 'launch.conditions',
        'launch.event_handlers', 'launch.events', 'launch.substitutions', 'launch.utilities', 'launch_ros',
        'launch_ros.actions')}
    modules['ament_index_python.packages'].get_package_share_directory = lambda package: f'/opt/share/{package}'
    modules['launch'].LaunchDescription = Action
    for name in ('DeclareLaunchArgument', 'EmitEvent', 'RegisterEventHandler'):
        setattr(modules['launch.actions'], name, Action)
    modules['launch.actions'].ExecuteProcess = ExecuteProcess
    modules['launch.actions'].OpaqueFunction = OpaqueFunction
    modules['launch.conditions'].IfCondition = IfCondition
    modules['launch.conditions'].UnlessCondition = UnlessCondition
    modules['launch.utilities'].perform_substitutions = perform_substitutions
    modules['launch.event_handlers'].OnProcessExit = Action
    modules['launch.events'].Shutdown = Action
    modules['launch.substitutions'].LaunchConfiguration = LaunchConfiguration
    modules['launch.substitutions'].PythonExpression = PythonExpression
    modules['launch_ros.actions'].Node = Action
    return modules


@pytest.fixture
def actions(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location('shark_launch_file', LAUNCH_FILE)
    assert spec is not None
    assert spec.loader is not None
    launch_file = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch_file)
    description = launch_file.generate_launch_description()
    (listed,) = description.args
    return list(listed)


def recorders(actions: list[Any], **arguments: str) -> list[list[str]]:
    values = {'free_run': 'false', 'mission': 'false', 'namespace': '', 'record': 'false', **arguments}
    return [a.kwargs['cmd'] for a in actions if isinstance(a, ExecuteProcess)
            and a.kwargs['condition'].holds(values)]


def test_free_run_records_on_sim_time(actions: list[Any]) -> None:
    assert recorders(actions, record='true', free_run='true') == [[*RECORD, '--use-sim-time']]


def test_paced_run_records_on_wall_time(actions: list[Any]) -> None:
    assert recorders(actions, record='true', free_run='false') == [RECORD]


@pytest.mark.parametrize('free_run', ['true', 'false'])
def test_no_recorder_unless_asked(actions: list[Any], free_run: str) -> None:
    assert recorders(actions, free_run=free_run) == []


def node_parameters(actions: list[Any], executable: str, **arguments: str) -> dict[str, Any]:
    values = {'free_run': 'false', 'mission': 'false', 'namespace': '', 'record': 'false', 'excite': 'false',
              'survey': 'false', 'robot_parameters': '', 'one_process': 'false', **arguments}
    (node,) = [a for a in actions if type(a) is Action and a.kwargs.get('executable') == executable]
    out: dict[str, Any] = {}
    for entry in node.kwargs['parameters']:
        if isinstance(entry, dict):
            out.update({k: v.value(values) if hasattr(v, 'value') else v for k, v in entry.items()})
    return out


def test_excite_runs_the_excitation_mission(actions: list[Any]) -> None:
    assert node_parameters(actions, 'mission_node', excite='true')['excite'] == 'True'
    assert node_parameters(actions, 'mission_node')['excite'] == 'False'


@pytest.mark.parametrize('executable', ['sim_node', 'gait_node', 'barycenter_node', 'autopilot_node'])
def test_robot_parameters_reach_every_node_of_the_model(actions: list[Any], executable: str) -> None:
    chosen = node_parameters(actions, executable, robot_parameters='/a/base.yaml:/b/overlay.yaml')
    assert chosen['robot_parameters'] == '/a/base.yaml:/b/overlay.yaml'


def started(actions: list[Any], **arguments: str) -> list[str]:
    """The executables of the Node actions that start with these launch arguments."""
    values = launch_arguments(**arguments)
    nodes = [n for a in actions if 'condition' not in a.kwargs or a.kwargs['condition'].holds(values)
             for n in (a.perform(values) if isinstance(a, OpaqueFunction) else [a])
             if isinstance(n, Action) and 'executable' in n.kwargs]
    return [n.kwargs['executable'] for n in nodes]


def launch_arguments(**arguments: str) -> dict[str, str]:
    return {'free_run': 'true', 'mission': 'false', 'survey': 'false', 'namespace': '', 'record': 'false',
            'excite': 'false', 'robot_parameters': '', 'one_process': 'false', **arguments}


@pytest.mark.parametrize('arguments', [{}, {'free_run': 'false'}, {'survey': 'true'},
                                       {'survey': 'true', 'free_run': 'false', 'robot_parameters': '/a.yaml:/b.yaml'},
                                       {'namespace': 'shark', 'mission': 'true'}])
def test_one_process_starts_the_robot_with_each_nodes_own_parameters(actions: list[Any],
                                                                     arguments: dict[str, str]) -> None:
    alone = started(actions, **arguments)
    together = started(actions, one_process='true', **arguments)
    robot_nodes = ['sim_node', 'gait_node', 'barycenter_node']
    assert alone[:3] == robot_nodes
    assert together == ['robot', *alone[3:]], 'the three as one process, the rest as they were'
    (opaque,) = [a for a in actions if isinstance(a, OpaqueFunction)]
    (robot,) = opaque.perform(launch_arguments(one_process='true', **arguments))
    assert robot.kwargs['namespace'].name == 'namespace'
    shared, own = robot.kwargs['parameters']
    assert shared == '/opt/share/shark_sim/config/shark.yaml'
    sections = yaml.safe_load(Path(own).read_text(encoding='utf-8'))
    Path(own).unlink()
    assert set(sections) == {f'/**/{name}' for name in robot_nodes}, 'each node its own section, in any namespace'
    for name in robot_nodes:
        # What launch_ros would give the node alone: each substituted value read as YAML.
        expected = {key: yaml.safe_load(text) if text else '' for key, text in
                    node_parameters(actions, name, **launch_arguments(**arguments)).items()}
        assert sections[f'/**/{name}']['ros__parameters'] == expected, name
    assert 'use_sim_time' not in sections['/**/sim_node']['ros__parameters']


def test_survey_starts_the_autopilot_arms_the_command_timeout_and_locksteps_on_the_autopilot(
        actions: list[Any]) -> None:
    assert started(actions, survey='true') == ['sim_node', 'gait_node', 'barycenter_node', 'autopilot_node',
                                               'survey_node']
    assert started(actions) == ['sim_node', 'gait_node', 'barycenter_node']
    for flag, timeout, rate in (('true', '2.0', str(UPDATE_RATE)), ('false', '0.0', '0.0')):
        chosen = node_parameters(actions, 'sim_node', survey=flag, free_run='true')
        assert (chosen['command_timeout'], chosen['lockstep_autopilot_rate']) == (timeout, rate)
        # The controllers' frames wait for the autopilot's ticks at the same rate, free-running only.
        for controller in ('gait_node', 'barycenter_node'):
            assert node_parameters(actions, controller, survey=flag, free_run='true')[
                'lockstep_autopilot_rate'] == rate
            assert node_parameters(actions, controller, survey=flag)['lockstep_autopilot_rate'] == '0.0'
    # The autopilot runs on its defaults, so the simulator's lockstep must hold at its default rate.
    autopilot = node_parameters(actions, 'autopilot_node', survey='true', free_run='true')
    assert 'update_rate' not in autopilot
    assert autopilot['lockstep'] == 'True'
    assert node_parameters(actions, 'autopilot_node', survey='true', free_run='false')['lockstep'] == 'False'
    # The launch ends when the survey node does, as it does with the mission.
    handlers = [a.args[0] for a in actions if type(a) is Action and a.args and isinstance(a.args[0], Action)]
    targets = [h.kwargs['target_action'].kwargs['executable'] for h in handlers]
    assert targets == ['mission_node', 'survey_node']
