"""The emulated shark on ROS 2 Jazzy: simulator, gait and barycenter nodes.

    ros2 launch shark_sim shark.launch.py [free_run:=true] [mission:=true | survey:=true] [excite:=true]
        [record:=true] [namespace:=shark] [robot_parameters:=BASE.yaml:OVERLAY.yaml] [one_process:=true]

The same parameter file as shark-launch (config/shark.yaml). free_run lets the
simulator run as fast as it can, in lockstep with the gait node's setpoints, and
publish /clock; the other nodes, and the recorder, then use sim time. mission runs
the default mission and shuts the launch down when it ends; excite runs the
excitation mission for shark-identify instead (with mission:=true). survey runs the
autopilot and the lawnmower survey (with the firmware's 2 s command timeout armed, and
when free-running the simulator and the controllers in lockstep with the autopilot's
ticks too) and shuts the launch down when the survey has printed its figures. robot_parameters is the nodes' robot
parameter files, ':'-separated: a base, then overlays merged over it (empty: the
packaged set). one_process runs sim_node, gait_node and barycenter_node as one
process (the robot executable, one executor), each with the parameters it would have
alone, as shark-launch --one-process does.
"""

import tempfile
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, ExecuteProcess, OpaqueFunction, RegisterEventHandler
from launch.conditions import IfCondition, UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch.utilities import perform_substitutions
from launch_ros.actions import Node

from shark_control.autopilot import UPDATE_RATE

ROBOT_NODES = (('shark_sim', 'sim_node'), ('shark_control', 'gait_node'), ('shark_control', 'barycenter_node'))


def _robot_process(context: Any, params: str, own: dict[str, list[dict[str, Any]]]) -> list[Node]:
    """The robot's nodes as one process: each node's own parameters in its section of a file.

    A parameter given to the process reaches all three (sim_node's real_time, the
    controllers' use_sim_time must not), a '/**/<node>' section only its node, in any
    namespace. Values are read as YAML, as launch_ros reads substituted parameters.
    """
    sections = {}
    for name, entries in own.items():
        values = {}
        for entry in entries:
            for key, value in entry.items():
                text = value if isinstance(value, str) else perform_substitutions(context, [value])
                values[key] = yaml.safe_load(text) if text else ''
        sections[f'/**/{name}'] = {'ros__parameters': values}
    with tempfile.NamedTemporaryFile('w', prefix='shark_robot_', suffix='.yaml', delete=False,
                                     encoding='utf-8') as file:
        yaml.safe_dump(sections, file)
    return [Node(package='shark_sim', executable='robot', namespace=LaunchConfiguration('namespace'),
                 output='screen', parameters=[params, file.name])]


def generate_launch_description() -> LaunchDescription:
    params = str(Path(get_package_share_directory('shark_sim')) / 'config' / 'shark.yaml')
    free_run = LaunchConfiguration('free_run')
    namespace = LaunchConfiguration('namespace')
    sim_time = {'use_sim_time': PythonExpression(["'", free_run, "' == 'true'"])}
    robot = {'robot_parameters': LaunchConfiguration('robot_parameters')}
    excite = {'excite': PythonExpression(["'", LaunchConfiguration('excite'), "' == 'true'"])}
    record = ['ros2', 'bag', 'record', '-s', 'mcap', '-a']
    mission = Node(package='shark_sim', executable='mission_node', namespace=namespace,
                   parameters=[sim_time, excite], output='screen',
                   condition=IfCondition(LaunchConfiguration('mission')))
    survey = LaunchConfiguration('survey')
    survey_node = Node(package='shark_sim', executable='survey_node', namespace=namespace,
                       parameters=[sim_time], output='screen', condition=IfCondition(survey))
    # Free-running with the autopilot (on its defaults, no parameter file: its rate), the simulator holds
    # at each of its ticks and the controllers' frames wait for the ticks before them.
    autopilot_lockstep = {'lockstep_autopilot_rate': PythonExpression(
        [f"{UPDATE_RATE} if '", survey, "' == 'true' and '", free_run, "' == 'true' else 0.0"])}
    # Each robot node's parameters beside the shared file, whether it runs alone or in the robot's one process.
    own = {'sim_node': [robot, {'real_time': PythonExpression(["'", free_run, "' != 'true'"]),
                                'lockstep': PythonExpression(["'", free_run, "' == 'true'"]),
                                'command_timeout': PythonExpression(["2.0 if '", survey, "' == 'true' else 0.0"])},
                        autopilot_lockstep],
           'gait_node': [sim_time, robot, autopilot_lockstep],
           'barycenter_node': [sim_time, robot, autopilot_lockstep]}
    one_process = LaunchConfiguration('one_process')
    return LaunchDescription([
        DeclareLaunchArgument('free_run', default_value='false', description='simulate as fast as possible'),
        DeclareLaunchArgument('one_process', default_value='false',
                              description='run sim_node, gait_node and barycenter_node as one process'),
        DeclareLaunchArgument('mission', default_value='false', description='run the default mission'),
        DeclareLaunchArgument('survey', default_value='false',
                              description='fly the lawnmower survey with the autopilot'),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of all nodes'),
        DeclareLaunchArgument('excite', default_value='false',
                              description='with mission:=true, the excitation mission for shark-identify'),
        DeclareLaunchArgument('robot_parameters', default_value='',
                              description="robot parameter files, ':'-separated: a base, then overlays"),
        *[Node(package=package, executable=name, namespace=namespace, output='screen',
               parameters=[params, *own[name]], condition=UnlessCondition(one_process))
          for package, name in ROBOT_NODES],
        OpaqueFunction(function=_robot_process, args=[params, own], condition=IfCondition(one_process)),
        mission,
        Node(package='shark_control', executable='autopilot_node', namespace=namespace, output='screen',
             parameters=[sim_time, robot, {'lockstep': PythonExpression(["'", free_run, "' == 'true'"])}],
             condition=IfCondition(survey)),
        survey_node,
        DeclareLaunchArgument('record', default_value='false', description='record every topic with rosbag2'),
        # Receive times must follow the clock the graph runs on: in a free run that is /clock, which Jazzy's
        # ros2 bag record follows only with --use-sim-time. One action per case keeps the command free of
        # empty arguments.
        ExecuteProcess(cmd=[*record, '--use-sim-time'], output='screen', condition=IfCondition(PythonExpression(
            ["'", LaunchConfiguration('record'), "' == 'true' and '", free_run, "' == 'true'"]))),
        ExecuteProcess(cmd=record, output='screen', condition=IfCondition(PythonExpression(
            ["'", LaunchConfiguration('record'), "' == 'true' and '", free_run, "' != 'true'"]))),
        RegisterEventHandler(OnProcessExit(target_action=mission, on_exit=[EmitEvent(event=Shutdown())])),
        RegisterEventHandler(OnProcessExit(target_action=survey_node, on_exit=[EmitEvent(event=Shutdown())])),
    ])
