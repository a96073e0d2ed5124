"""shark-sweep: a parameter sweep through the real node graph, one bag per case.

For each case (frequency, offset, fin angle) it launches the graph free-running on
sim time with a recorder, commands the gait once the clock runs, lets ``--duration``
seconds of sim time pass, stops the graph, then analyzes every bag with
shark-analyze's metrics and sets them beside the batch model's for the same case
(full 6-DOF, same start depth, same averaging window). The batch runs each case
twice: with the graph's actuation (gait setpoints once per servo frame, followed by
the servo model), which the graph must match, and with the paper's kinematic
joints, whose difference from the first is the servos' own effect.

``--batch`` skips the graph: the batch model alone (the graph's actuation) over the
whole product of cases, which may be thousands, on Dask distributed: a local
cluster of ``--workers`` processes by default, ``--scheduler ADDRESS`` for a running
cluster, ``--in-process`` for no Dask at all; the metrics are the same in all three.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from shark_backend import Node, message, qos_profile_sensor_data, ros
from shark_bag.analyze import analyze, plot_sweep
from shark_control.commands import COMMAND_QOS
from shark_description.errors import ParameterError
from shark_description.parameters import SharkParameters, add_robot_parameters_argument, load_parameter_files
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.launcher import NODES, Graph, NodeProcess
from shark_sim.model.vehicle import DofSet

INITIAL_DEPTH = 40.0  # m: the slowest climb and the steepest dive in 100 s stay clear of surface and seabed
SEABED_DEPTH = 200.0  # m
GROUND_TRUTH_RATE = 250.0  # Hz, odometry in the sweep's bags and the batch's sampling
# Near zero a relative difference says nothing: below these magnitudes (SI units of each
# metric, deg/s for the yaw rate) a batch figure counts as zero and only the absolute
# difference is reported.
ZERO = {'mean_speed_m_s': 0.01, 'yaw_rate_deg_s': 0.1, 'diving_velocity_m_s': 0.01}


def case_params(path: Path) -> Path:
    """The node parameter file for sweep runs."""
    # Ground truth at five samples per 50 Hz servo frame: at one sample per frame it would always catch
    # the frame's ripple (about 3 % of the yaw rate) at one phase, and the averages would carry that bias.
    document = {
        'sim_node': {'ros__parameters': {'rate_hz': 1000.0, 'real_time': False, 'seed': 1, 'terrain': 'flat',
                                         'seabed_depth': SEABED_DEPTH, 'initial_depth': INITIAL_DEPTH,
                                         'max_real_time_factor': 10.0, 'lockstep': True,
                                         'joint_state_rate': GROUND_TRUTH_RATE}},
    }
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


class Commander:
    """The sweep's own node: watches /clock and sends each case's gait command."""

    def __init__(self) -> None:
        self.node = Node('sweep_node')
        self.command_type = message('shark_interfaces/msg/GaitCommand')
        self.now: list[float] = []
        self.setpoints = 0
        self.node.create_subscription(message('rosgraph_msgs/msg/Clock'), '/clock', self._on_clock,
                                      qos_profile_sensor_data)
        self.node.create_subscription(message('sensor_msgs/msg/JointState'), 'tail/setpoint', self._on_setpoint, 10)

    def _on_setpoint(self, msg: Any) -> None:
        self.setpoints += 1

    def _on_clock(self, msg: Any) -> None:
        self.now.append(msg.clock.sec + msg.clock.nanosec * 1e-9)


def _check_running(graph: Graph, bag: Path) -> None:
    """Raise at once when a node of the case's graph has ended."""
    ended = graph.poll()
    if ended:
        raise RuntimeError(f'{bag.name}: {", ".join(f"{n} exited with {c}" for n, c in ended.items())} '
                           'before the case was done')


def run_case(bag: Path, params_file: Path, frequency: float, offset: float, fin: float, duration: float,
             commander: Commander, env: dict[str, str]) -> None:
    """One case through the graph, recorded into ``bag``; the robot's three nodes as one process, as the main job
    runs them (the same bytes as three, in less time)."""
    recorder = NodeProcess('recorder_node', 'shark_bag.recorder', ('-p', f'output:={bag}'), sim_time=False)
    graph = Graph([recorder, *NODES], params_file, True, env, one_process=True)
    node, now, command_type = commander.node, commander.now, commander.command_type
    now.clear()
    commander.setpoints = 0
    # A publisher per case: commands are latched (transient local), and the next case's
    # gait node must not start on this case's command.
    publisher = node.create_publisher(command_type, 'gait/command', COMMAND_QOS)
    try:
        deadline = time.monotonic() + 120.0
        # Command only once the gait node is live (its setpoints flow on the running clock) and the
        # recorder listens too: else the free-running sim leaves the shark idle while the controller
        # starts, and the batch model, commanded at t = 0, would be compared with a late start.
        while (commander.setpoints < 5 or publisher.get_subscription_count() < 2) \
                and time.monotonic() < deadline:
            _check_running(graph, bag)
            ros.spin_once(node, timeout_sec=0.05)
        if not now:
            raise RuntimeError(f'{bag.name}: the simulator never published /clock')
        command = command_type(frequency=frequency, offset=offset, pectoral_fin_angle=fin, enable=True)
        command.header.stamp.sec, command.header.stamp.nanosec = int(now[-1]), round(now[-1] % 1 * 1e9)
        start = now[-1]
        publisher.publish(command)
        while now[-1] < start + duration:
            _check_running(graph, bag)
            if time.monotonic() > deadline + duration * 2:
                raise RuntimeError(f'{bag.name}: sim time stalled at {now[-1]:.1f} s')
            ros.spin_once(node, timeout_sec=0.05)
    finally:
        codes = graph.stop()
        node.destroy_publisher(publisher)
    if any(codes.values()):
        raise RuntimeError(f'{bag.name}: nodes exited with {codes}')


def batch_metrics(params: SharkParameters, cases: list[tuple[float, float, float]], duration: float,
                  settle: float, actuation: Actuation, dt: float = 1e-3) -> list[dict[str, float]]:
    """The batch model's metrics for the same cases and averaging window.

    Sampled at the rate of the sweep's ground truth, so the means take in the same
    phases of the servo frame; ``dt`` is the integration step (s), the simulator's 1 ms by default.
    """
    batch = simulate(params, [Case(f'{i}', f, o, a, DofSet.FULL, initial_depth=INITIAL_DEPTH, actuation=actuation)
                              for i, (f, o, a) in enumerate(cases)], duration, dt=dt,
                     sample_period=1.0 / GROUND_TRUTH_RATE)
    out = []
    for i, (f, _, _) in enumerate(cases):
        t, x = batch.t, batch.x[i]
        periods = math.floor((duration - settle) * f)
        window = t > duration - periods / f
        speed = np.hypot(x[window, 6], x[window, 7])
        out.append({'mean_speed_m_s': float(np.mean(speed)),
                    'yaw_rate_deg_s': -math.degrees(float(np.mean(x[window, 11]))),  # FRD -> FLU
                    'diving_velocity_m_s': float(np.polyfit(t[window], x[window, 2], 1)[0])})
    return out


def _metrics_of(cases: list[tuple[float, float, float]], params: SharkParameters, duration: float,
                settle: float, actuation: Actuation, dt: float) -> list[dict[str, float]]:
    return batch_metrics(params, cases, duration, settle, actuation, dt)


def sweep_metrics_on(dask: Any, params: SharkParameters, cases: Sequence[tuple[float, float, float]],
                     duration: float, settle: float, actuation: Actuation, chunk: int = 100,
                     label: str | None = None, dt: float = 1e-3) -> list[dict[str, float]]:
    """:func:`batch_metrics` of every case on the Dask client ``dask``, chunk by chunk on its workers."""
    from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only here

    return distributed.rows_on(dask, _metrics_of, cases, params, duration, settle, actuation, dt, chunk=chunk,
                               label=label)


def relative(value: dict[str, float], reference: dict[str, float]) -> dict[str, float]:
    """(value - reference) / |reference| per metric; NaN where the reference is about zero (``ZERO``)."""
    return {k: (value[k] - reference[k]) / abs(reference[k]) if abs(reference[k]) > ZERO[k] else math.nan
            for k in reference}


def percent(differences: dict[str, float]) -> str:
    """The finite relative differences as signed percentages."""
    return ', '.join(f'{k} {100 * v:+.2f} %' for k, v in differences.items() if math.isfinite(v))


def batch_sweep(args: argparse.Namespace, params: SharkParameters, cases: list[tuple[float, float, float]]) -> int:
    """``--batch``: the batch model's metrics of every case, on Dask (or in process), into sweep.json."""
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    label = f'{len(cases)} cases'
    if args.in_process:
        metrics = batch_metrics(params, cases, args.duration, args.settle, Actuation.SERVO)
        where = 'in process'
    else:
        from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only here

        with distributed.client(args.scheduler, args.workers) as dask:
            metrics = sweep_metrics_on(dask, params, cases, args.duration, args.settle, Actuation.SERVO,
                                       args.chunk, label)
            where = f'on Dask ({args.scheduler or f"local cluster of {args.workers} workers"})'
    wall = time.monotonic() - start
    rows = [{'frequency_hz': f, 'offset_deg': math.degrees(o), 'fin_angle_deg': math.degrees(a), 'batch': m}
            for (f, o, a), m in zip(cases, metrics, strict=True)]
    document = {'batch': {'cases': len(cases), 'duration_s': args.duration, 'settle_s': args.settle,
                          'where': where, 'wall_time_s': wall}, 'cases': rows}
    (args.out / 'sweep.json').write_text(json.dumps(document, indent=2), encoding='utf-8')
    print(f'{len(cases)} batch cases {where} in {wall:.1f} s; wrote {args.out}/sweep.json')
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    parser = argparse.ArgumentParser(prog='shark-sweep', description=__doc__.splitlines()[0])
    parser.add_argument('--frequencies', type=float, nargs='+', default=[1.0], help='Hz')
    parser.add_argument('--offsets', type=float, nargs='+', default=[0.0], help='deg')
    parser.add_argument('--fins', type=float, nargs='+', default=[0.0], help='deg')
    parser.add_argument('--duration', type=float, default=70.0, help='sim seconds per case')
    parser.add_argument('--settle', type=float, default=40.0,
                        help='sim seconds skipped before averaging: the pitch, and with it the dive, settles slowly')
    parser.add_argument('--out', type=Path, default=Path('out/sweep'))
    parser.add_argument('--batch', action='store_true',
                        help='batch model only (no graph, no bags), on Dask distributed unless --in-process')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='--batch: the Dask scheduler to use (default: a local cluster)')
    parser.add_argument('--workers', type=int, default=2, help='--batch: processes of the local Dask cluster')
    parser.add_argument('--chunk', type=int, default=100, help='--batch: cases per Dask task')
    parser.add_argument('--in-process', action='store_true', help='--batch: in this process, without Dask')
    add_robot_parameters_argument(parser)
    args = parser.parse_args(argv)
    shortest = 2.0 / min(args.frequencies)
    if not 0.0 <= args.settle <= args.duration - shortest:
        parser.error(f'--settle: must be from 0 to --duration minus two periods of the slowest beat '
                     f'({args.duration - shortest:g} s), got {args.settle:g} s')
    if min(args.frequencies) <= 0.0:
        parser.error('--frequencies: every frequency must be above 0 Hz (the metrics average whole periods)')
    try:
        params = load_parameter_files(args.params)
    except (ParameterError, OSError) as err:
        print(f'shark-sweep: {err}', file=sys.stderr)
        return 2
    cases = [(f, math.radians(o), math.radians(a))
             for f, o, a in itertools.product(args.frequencies, args.offsets, args.fins)]
    if args.batch:
        return batch_sweep(args, params, cases)
    args.out.mkdir(parents=True, exist_ok=True)
    bags_dir = args.out / 'bags'
    params_file = case_params(args.out / 'sweep_params.yaml')
    ros.init(args=['shark-sweep'])
    commander = Commander()
    bags = [bags_dir / f'case_{i:03d}_f{f:g}_o{math.degrees(o):g}_a{math.degrees(a):g}'
            for i, (f, o, a) in enumerate(cases)]
    taken = [bag for bag in bags if bag.exists()]
    if taken:
        print(f'shark-sweep: --out {args.out}: {len(taken)} case bags exist already ({taken[0]}, ...); '
              'rosbag2 never overwrites a bag, so choose a new --out', file=sys.stderr)
        return 2
    try:
        for i, ((f, o, a), bag) in enumerate(zip(cases, bags, strict=True)):
            print(f'case {i + 1}/{len(cases)}: {bag.name}', flush=True)
            run_case(bag, params_file, f, o, a, args.duration, commander, dict(os.environ))
    finally:
        commander.node.destroy_node()
        ros.try_shutdown()
    results = [analyze(bag, params, args.settle) for bag in bags]
    reference = batch_metrics(params, cases, args.duration, args.settle, Actuation.SERVO)
    kinematic = batch_metrics(params, cases, args.duration, args.settle, Actuation.KINEMATIC)
    rows: list[dict[str, Any]] = []
    for (f, o, a), result, batch, ideal in zip(cases, results, reference, kinematic, strict=True):
        graph = {k: result['segments'][-1]['ground_truth'][k] for k in batch}
        rows.append({'frequency_hz': f, 'offset_deg': math.degrees(o), 'fin_angle_deg': math.degrees(a),
                     'graph': graph, 'batch': batch, 'batch_kinematic_joints': ideal,
                     'relative_difference': relative(graph, batch),
                     'absolute_difference': {k: graph[k] - batch[k] for k in batch},
                     'servo_effect': relative(batch, ideal)})
    swept = plot_sweep(results, args.out / 'sweep.png') if len(results) > 1 else None
    (args.out / 'sweep.json').write_text(json.dumps({'swept': swept, 'cases': rows}, indent=2), encoding='utf-8')
    for row in rows:
        print(f'f {row["frequency_hz"]:g} Hz, offset {row["offset_deg"]:g} deg, fin {row["fin_angle_deg"]:g} deg: '
              f'graph vs batch {percent(row["relative_difference"])}; '
              f'servos vs kinematic joints {percent(row["servo_effect"])}')
    print(f'wrote {args.out}/sweep.json')
    return 0


if __name__ == '__main__':
    sys.exit(main())
