"""shark-launch: the node graph of launch/shark.launch.py, for machines without ROS.

Starts sim_node, gait_node and barycenter_node (and the mission, with
``--mission``, or the excitation mission for shark-identify, with ``--excite``, or
the autopilot and the lawnmower survey over the reef, with ``--survey``) as
separate processes with the same parameter file the Jazzy launch file passes,
prefixes their output with their names, and shuts them all down on Ctrl-C (SIGINT
to each, SIGKILL after a grace period), or when the mission or the time limit
ends. ``--free-run`` lets the simulator run as fast as it can on sim time, the
others following /clock. ``--one-process`` runs sim_node, gait_node and
barycenter_node as one process (``shark_sim.robot``, one executor), the rest of the
graph as before. ``--robot-parameters BASE OVERLAY...`` gives the nodes that read
the robot's parameter set their ``robot_parameters``.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO

import yaml

from shark_control.autopilot import UPDATE_RATE
from shark_description.errors import ParameterError
from shark_description.parameters import add_robot_parameters_argument, load_parameter_files
from shark_description.share import share_directory

GRACE_S = 5.0
POLL_S = 0.02  # how often the launcher looks for an ended process: the graph stops this soon after its mission


@dataclass(frozen=True)
class NodeProcess:
    """How to start one node."""

    name: str
    module: str
    extra: tuple[str, ...] = ()
    sim_time: bool = True  # follows /clock when the graph free-runs (a recorder keeps the wall clock)


NODES = (
    NodeProcess('sim_node', 'shark_sim.sim_node'),
    NodeProcess('gait_node', 'shark_control.gait_node'),
    NodeProcess('barycenter_node', 'shark_control.barycenter_node'),
)
MISSION = NodeProcess('mission_node', 'shark_sim.mission')
AUTOPILOT = NodeProcess('autopilot_node', 'shark_control.autopilot_node')
SURVEY = NodeProcess('survey_node', 'shark_sim.survey_node')
# A survey runs with the firmware's command timeout armed: the autopilot sends a gait command every tick,
# so two seconds without one means it died, and the robot surfaces.
SURVEY_SIM = NodeProcess('sim_node', 'shark_sim.sim_node', ('-p', 'command_timeout:=2.0'))
# The emulated robot as one process: the simulator and the controllers that answer its every frame.
ROBOT = NodeProcess('robot', 'shark_sim.robot')
ROBOT_MEMBERS = tuple(node.name for node in NODES)
RECORDER = 'recorder_node'
RECORDER_HEAD_START_S = 2.0  # its start-up, imports included, before the graph appears


# The nodes that read the robot's parameter set (their robot_parameters parameter).
ROBOT_NODES = ('sim_node', 'gait_node', 'barycenter_node', 'autopilot_node')


def robot_parameters_rule(files: Sequence[Path]) -> tuple[str, ...]:
    """``-p robot_parameters:=A:B`` for these files (absolute, joined by os.pathsep); () for none."""
    if not files:
        return ()
    return ('-p', f'robot_parameters:={os.pathsep.join(str(Path(f).resolve()) for f in files)}')


def default_params_file() -> Path:
    """The packaged node parameter file (config/shark.yaml of shark_sim)."""
    return share_directory('shark_sim', 'config/shark.yaml') / 'config' / 'shark.yaml'


def autopilot_rate(params_file: Path) -> float:
    """The autopilot's update_rate (Hz) in a node parameter file: under a key naming autopilot_node or ``/**``."""
    document = yaml.safe_load(params_file.read_text(encoding='utf-8')) or {}
    for key, entry in document.items():
        if str(key).rsplit('/', 1)[-1] in ('autopilot_node', '**') and isinstance(entry, dict):
            rate = (entry.get('ros__parameters') or {}).get('update_rate')
            if rate is not None:
                return float(rate)
    return UPDATE_RATE


def node_rules(node: NodeProcess, free_run: bool, extra: Sequence[str] = ()) -> list[str]:
    """The ROS arguments ``node`` gets beside the shared parameter file."""
    args: list[str] = []
    if free_run:
        if node.name == 'sim_node':
            # Lockstep: a free run is the same run however loaded the machine (the controller never lags).
            args += ['-p', 'real_time:=false', '-p', 'lockstep:=true']
        elif node.sim_time:
            args += ['-p', 'use_sim_time:=true']
    return [*args, *node.extra, *extra]


def node_command(node: NodeProcess, params_file: Path, free_run: bool, extra: Sequence[str] = ()) -> list[str]:
    """The command line that starts ``node`` with the shared parameters."""
    return [sys.executable, '-m', node.module, '--ros-args', '--params-file', str(params_file),
            *node_rules(node, free_run, extra)]


def scoped_rules(members: Sequence[NodeProcess], free_run: bool) -> list[str]:
    """Each node's ``-p`` rules scoped to it (``-p node:name:=value``), for nodes that share a process.

    An unscoped rule reaches every node of its process: sim_node's ``real_time`` and the
    controllers' ``use_sim_time`` must not.
    """
    scoped: list[str] = []
    for member in members:
        rules = node_rules(member, free_run)
        for flag, rule in zip(rules[::2], rules[1::2], strict=True):
            if flag != '-p' or ':=' not in rule:
                raise ValueError(f'{member.name}: {flag} {rule}: only -p name:=value rules can share a process')
            scoped += ['-p', f'{member.name}:{rule}']
    return scoped


def graph_commands(nodes: Sequence[NodeProcess], params_file: Path, free_run: bool,
                   one_process: bool = False) -> list[tuple[str, list[str]]]:
    """Each process's name and command line, in start order.

    With ``one_process``, sim_node, gait_node and barycenter_node become one process,
    ``robot``, where the first of them would have started.
    """
    commands = [(node.name, node_command(node, params_file, free_run)) for node in nodes]
    members = [node for node in nodes if node.name in ROBOT_MEMBERS]
    if not one_process or not members:
        return commands
    at = next(i for i, (name, _) in enumerate(commands) if name in ROBOT_MEMBERS)
    others = [command for command in commands if command[0] not in ROBOT_MEMBERS]
    # Everything before the first member is another node, so ``at`` is its place among the others too.
    others.insert(at, (ROBOT.name, [*node_command(ROBOT, params_file, False), *scoped_rules(members, free_run)]))
    return others


def _relay(name: str, stream: IO[str], sink: IO[str]) -> None:
    for line in stream:
        sink.write(f'[{name}] {line}')
        sink.flush()


class Graph:
    """The running processes."""

    def __init__(self, nodes: Sequence[NodeProcess], params_file: Path, free_run: bool,
                 env: dict[str, str] | None = None, reverse: bool = False, one_process: bool = False) -> None:
        self.processes: dict[str, subprocess.Popen[str]] = {}
        # A recorder starts first, so it has subscribed before the others publish; ``reverse`` starts the
        # others last to first (a run must not depend on the order).
        ordered = sorted(reversed(nodes) if reverse else nodes, key=lambda n: n.name != RECORDER)
        if free_run and any(node.name == AUTOPILOT.name for node in nodes):
            # Lockstep with the autopilot too: the simulator holds at each of its ticks, each tick waits for
            # the sensor samples sent by its time, and the controllers' frames for the ticks before them.
            rate = ('-p', f'lockstep_autopilot_rate:={autopilot_rate(params_file)}')
            lockstep = {'sim_node': rate, 'gait_node': rate, 'barycenter_node': rate,
                        AUTOPILOT.name: ('-p', 'lockstep:=true')}
            ordered = [replace(n, extra=(*n.extra, *lockstep.get(n.name, ()))) for n in ordered]
        for name, command in graph_commands(ordered, params_file, free_run, one_process):
            # Own session: a terminal's Ctrl-C reaches the launcher only, which forwards it once.
            process = subprocess.Popen(command, env=env, text=True, stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, bufsize=1, start_new_session=True)
            assert process.stdout is not None
            threading.Thread(target=_relay, args=(name, process.stdout, sys.stdout), daemon=True).start()
            self.processes[name] = process
            if name == RECORDER:
                time.sleep(RECORDER_HEAD_START_S)

    def poll(self) -> dict[str, int]:
        """Exit codes of the processes that have ended."""
        return {name: code for name, p in self.processes.items() if (code := p.poll()) is not None}

    def stop(self) -> dict[str, int]:
        """SIGINT every process, SIGKILL what is left after the grace period; their exit codes."""
    # The recorder closes its bag on SIGINT like the others; stopping all at once loses at most the
    # messages in flight at that instant.
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + GRACE_S
        codes = {}
        for name, process in self.processes.items():
            try:
                codes[name] = process.wait(max(deadline - time.monotonic(), 0.01))
            except subprocess.TimeoutExpired:
                process.kill()
                codes[name] = process.wait()
                print(f'shark-launch: {name} ignored SIGINT for {GRACE_S:g} s and was killed', file=sys.stderr)
        return codes


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns 0 when every node exited cleanly."""
    parser = argparse.ArgumentParser(prog='shark-launch', description=__doc__.splitlines()[0])
    parser.add_argument('--params-file', type=Path, default=None, help='node parameter file')
    parser.add_argument('--free-run', action='store_true', help='simulate as fast as possible on sim time')
    parser.add_argument('--mission', action='store_true', help='run the default mission, then stop')
    parser.add_argument('--excite', action='store_true',
                        help='run the excitation mission for shark-identify (frequency steps, offset doublets, fin '
                        'and weight steps), then stop; record it with --record')
    parser.add_argument('--survey', action='store_true',
                        help='fly the lawnmower survey with the autopilot, print its figures, then stop')
    parser.add_argument('--timeout', type=float, default=0.0, help='stop after this many wall seconds (0: never)')
    parser.add_argument('--one-process', action='store_true',
                        help='run sim_node, gait_node and barycenter_node in one process (one executor), so that '
                        'lockstep\'s round trips stay in it: faster on a machine with few cores')
    parser.add_argument('--reverse-start', action='store_true',
                        help='start the nodes in the reverse order (the recorder still first)')
    parser.add_argument('--record', metavar='BAG', nargs='?', const='', default=None,
                        help='record every topic into this bag folder (default bags/rosbag2_<date>-<time>)')
    add_robot_parameters_argument(parser)
    args = parser.parse_args(argv)
    params_file = args.params_file or default_params_file()
    if not params_file.is_file():
        print(f'shark-launch: --params-file {params_file}: no such file', file=sys.stderr)
        return 2
    try:
        load_parameter_files(args.params)  # a bad file or overlay fails here, not in three nodes at once
    except (ParameterError, OSError) as err:
        print(f'shark-launch: --robot-parameters: {err}', file=sys.stderr)
        return 2
    if (args.mission or args.excite) and args.survey:
        print('shark-launch: --survey runs without --mission or --excite', file=sys.stderr)
        return 2
    robot = robot_parameters_rule(args.params)
    mission = replace(MISSION, extra=('-p', 'excite:=true')) if args.excite else MISSION
    nodes = [*NODES, mission] if args.mission or args.excite else list(NODES)
    if args.survey:
        nodes = [SURVEY_SIM if node.name == 'sim_node' else node for node in nodes] + [AUTOPILOT, SURVEY]
    final = MISSION.name if args.mission or args.excite else SURVEY.name if args.survey else None
    if robot:
        nodes = [replace(n, extra=(*n.extra, *robot)) if n.name in ROBOT_NODES else n for n in nodes]
    if args.record is not None:
        nodes.append(NodeProcess(RECORDER, 'shark_bag.recorder', ('-p', f'output:={args.record}'), sim_time=False))
    graph = Graph(nodes, params_file, args.free_run, dict(os.environ), args.reverse_start, args.one_process)
    start = time.monotonic()
    try:
        while True:
            ended = graph.poll()
            if final is not None and final in ended:
                break
            if any(name != final for name in ended):
                print(f'shark-launch: {", ".join(ended)} exited early', file=sys.stderr)
                break
            if args.timeout and time.monotonic() - start > args.timeout:
                print(f'shark-launch: time limit of {args.timeout:g} s reached', file=sys.stderr)
                break
            time.sleep(POLL_S)
    except KeyboardInterrupt:
        pass
    codes = graph.stop()
    failed = {name: code for name, code in codes.items() if code != 0}
    if failed:
        print(f'shark-launch: non-zero exit codes {failed}', file=sys.stderr)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
