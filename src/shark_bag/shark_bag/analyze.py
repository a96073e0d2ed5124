"""shark-analyze: maneuverability metrics from recorded bags, as a lab works from recordings.

Splits each bag at its gait commands and, for every segment, averages whole gait
periods after the settling time: mean speed and the time to reach it, yaw rate and
turning radius (a circle fitted to one point per gait period), diving velocity.
Each metric comes twice: from ground truth (/odom) and from the sensors alone (depth
from /depth/pressure, turn rate and heading from /imu/data). Writes analysis.json
and one PNG per bag (path in 3-D and from above, speed, depth and attitude over
time); given several bags, also plots each metric against the parameter they sweep.
Where the bag carries the simulator's seabed (/sim/terrain, the terrain spec the
height map is rebuilt from), a second PNG per bag draws the path over it; the
collisions (/sim/collisions), failsafe changes (/failsafe/status) and the battery
(/battery/state: energy and charge used) go into the JSON. A survey's bag
(/survey/plan) also gets survey_node's figures, printed and in the JSON, and a
PNG of the track over the seabed (shark_bag.survey).
Times are the messages' header stamps (sim time for a free-running run), s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader

from shark_bag import survey
from shark_bag.columns import decode_columns, header_seconds
from shark_bag.errors import BagError
from shark_description.errors import ParameterError
from shark_description.parameters import SharkParameters, add_robot_parameters_argument, load_parameter_files
from shark_sim import metrics
from shark_sim.reproduce import finite_or_none
from shark_sim.terrain import HeightMap, TerrainError, TerrainSpec, load_terrain
from shark_types import typestore

FloatArray = NDArray[np.float64]
TOPICS = {'/odom': 'nav_msgs/msg/Odometry', '/imu/data': 'sensor_msgs/msg/Imu',
          '/depth/pressure': 'sensor_msgs/msg/FluidPressure', '/gait/command': 'shark_interfaces/msg/GaitCommand',
          '/sim/terrain': 'std_msgs/msg/String', '/sim/collisions': 'std_msgs/msg/UInt32',
          '/failsafe/status': 'shark_interfaces/msg/FailsafeStatus', '/battery/state': 'sensor_msgs/msg/BatteryState'}
TERRAIN_MARGIN_M = 10.0  # of seabed drawn around the path
TURNING_YAW_RATE_DEG_S = 1.0  # below this a segment counts as straight: no circle is fitted


@dataclass
class BagData:
    """The series analysis needs, in ROS frames (ENU, FLU), times in s."""

    odom_t: FloatArray
    position: FloatArray  # (N, 3) ENU, m
    velocity: FloatArray  # (N, 3) body FLU, m/s
    yaw_rate: FloatArray  # (N,) about FLU z, rad/s
    attitude: FloatArray  # (N, 3) roll, pitch, yaw (ENU/FLU), rad
    imu_t: FloatArray
    imu_yaw: FloatArray
    imu_rate: FloatArray
    pressure_t: FloatArray
    pressure: FloatArray
    commands: list[tuple[float, float, float, float, bool]] = field(default_factory=list)
    terrain: TerrainSpec | None = None
    collisions: int = 0
    failsafe: list[tuple[float, int, int, str]] = field(default_factory=list)  # stamp, state, causes, reason
    battery: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))  # stamp, voltage, current, charge


def _stamp(msg: Any) -> float:
    return float(msg.header.stamp.sec) + float(msg.header.stamp.nanosec) * 1e-9


def euler(x: FloatArray, y: FloatArray, z: FloatArray, w: FloatArray) -> FloatArray:
    """Roll, pitch, yaw (rad), (N, 3), of N quaternions, zyx convention."""
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.column_stack([roll, pitch, yaw])


_ODOM = ('header.stamp.sec', 'header.stamp.nanosec', 'pose.pose.position.x', 'pose.pose.position.y',
         'pose.pose.position.z', 'pose.pose.orientation.x', 'pose.pose.orientation.y', 'pose.pose.orientation.z',
         'pose.pose.orientation.w', 'twist.twist.linear.x', 'twist.twist.linear.y', 'twist.twist.linear.z',
         'twist.twist.angular.z')
_IMU = ('header.stamp.sec', 'header.stamp.nanosec', 'orientation.x', 'orientation.y', 'orientation.z',
        'orientation.w', 'angular_velocity.z')
_PRESSURE = ('header.stamp.sec', 'header.stamp.nanosec', 'fluid_pressure')


def load(bag: Path) -> BagData:
    """Decode the topics the analysis uses from one bag folder."""
    store = typestore()
    raws: dict[str, list[bytes]] = {topic: [] for topic in TOPICS}
    log_times: dict[str, list[int]] = {topic: [] for topic in TOPICS}
    try:
        with Reader(bag) as reader:
            wanted = [c for c in reader.connections if c.topic in TOPICS]
            for connection in wanted:
                if connection.msgtype != TOPICS[connection.topic]:
                    raise BagError(f'{bag}: {connection.topic} is {connection.msgtype}, '
                                   f'expected {TOPICS[connection.topic]}')
            for connection, log_time, raw in reader.messages(connections=wanted):
                raws[connection.topic].append(raw)
                log_times[connection.topic].append(log_time)
        odom = decode_columns(store, TOPICS['/odom'], raws['/odom'], _ODOM)
        imu = decode_columns(store, TOPICS['/imu/data'], raws['/imu/data'], _IMU)
        pressure = decode_columns(store, TOPICS['/depth/pressure'], raws['/depth/pressure'], _PRESSURE)
        gait: list[Any] = [store.deserialize_cdr(raw, TOPICS['/gait/command']) for raw in raws['/gait/command']]
        extra: dict[str, list[Any]] = {topic: [store.deserialize_cdr(raw, TOPICS[topic]) for raw in raws[topic]]
                 for topic in ('/sim/terrain', '/sim/collisions', '/failsafe/status', '/battery/state')}
        terrain = TerrainSpec.from_json(extra['/sim/terrain'][-1].data) if extra['/sim/terrain'] else None
    except (BagError, TerrainError):
        raise
    except Exception as err:  # rosbags raises its own error kinds for unreadable bags
        raise BagError(f'{bag}: cannot read the bag: {err}') from err
    if len(raws['/odom']) < 2:
        raise BagError(f'{bag}: needs /odom to analyze, found {len(raws["/odom"])} messages')
    odom_t = header_seconds(odom)
    logs = np.array(log_times['/odom'], dtype=np.float64)
    commands = []
    for log_time, msg in zip(log_times['/gait/command'], gait, strict=True):
        when = _stamp(msg) if msg.header.stamp.sec or msg.header.stamp.nanosec else float(
            np.interp(log_time, logs, odom_t))  # unstamped: place it by receive time
        commands.append((when, float(msg.frequency), float(msg.offset), float(msg.pectoral_fin_angle),
                         bool(msg.enable)))
    quaternion = [odom[f'pose.pose.orientation.{axis}'] for axis in 'xyzw']
    imu_quaternion = [imu[f'orientation.{axis}'] for axis in 'xyzw']
    return BagData(
        odom_t=odom_t,
        position=np.column_stack([odom[f'pose.pose.position.{axis}'] for axis in 'xyz']),
        velocity=np.column_stack([odom[f'twist.twist.linear.{axis}'] for axis in 'xyz']),
        yaw_rate=odom['twist.twist.angular.z'],
        attitude=euler(*quaternion),
        imu_t=header_seconds(imu),
        imu_yaw=np.unwrap(euler(*imu_quaternion)[:, 2]) if raws['/imu/data'] else np.zeros(0),
        imu_rate=imu['angular_velocity.z'],
        pressure_t=header_seconds(pressure),
        pressure=pressure['fluid_pressure'],
        commands=sorted(commands),
        terrain=terrain,
        collisions=max((int(m.data) for m in extra['/sim/collisions']), default=0),
        failsafe=[(_stamp(m), int(m.state), int(m.causes), str(m.reason)) for m in extra['/failsafe/status']],
        battery=np.array([(_stamp(m), m.voltage, m.current, m.charge) for m in extra['/battery/state']],
                         dtype=np.float64).reshape(-1, 4),
    )


def _window(t: FloatArray, start: float, end: float) -> NDArray[np.bool_]:
    return (t >= start) & (t <= end)


def _whole_periods(start: float, end: float, frequency: float) -> tuple[float, float]:
    """The latest span of whole gait periods inside [start, end]."""
    periods = math.floor((end - start) * frequency)
    return end - periods / frequency, end


def segment_metrics(data: BagData, start: float, end: float, frequency: float, settle: float,
                    params: SharkParameters) -> dict[str, Any]:
    """Metrics of one segment, from ground truth and from the sensors."""
    out: dict[str, Any] = {'start_s': start, 'end_s': end}
    if frequency <= 0.0 or end - start - settle < 2.0 / frequency:
        out['note'] = 'too short or gait off: no period-averaged metrics'
        return out
    low, high = _whole_periods(start + settle, end, frequency)
    win = _window(data.odom_t, low, high)
    t = data.odom_t[win]
    speed = np.hypot(data.velocity[win, 0], data.velocity[win, 1])
    yaw_rate = float(np.mean(data.yaw_rate[win]))
    seg = _window(data.odom_t, start, end)
    cruise = float(np.mean(speed))
    seg_speed = np.hypot(data.velocity[seg, 0], data.velocity[seg, 1])
    # The time to cruise speed means something only for a segment that starts from rest.
    from_rest = seg_speed.size > 0 and seg_speed[0] < 0.1 * cruise
    rise = metrics.rise_time(data.odom_t[seg] - start, seg_speed, frequency, cruise) if from_rest else math.nan
    truth: dict[str, Any] = {
        'mean_speed_m_s': cruise,
        'time_to_95_s': rise,
        'yaw_rate_deg_s': math.degrees(yaw_rate),
        'diving_velocity_m_s': -float(np.polyfit(t, data.position[win, 2], 1)[0]),
        'max_abs_pitch_deg': math.degrees(float(np.max(np.abs(data.attitude[seg, 1])))),
        'max_abs_roll_deg': math.degrees(float(np.max(np.abs(data.attitude[seg, 0])))),
    }
    if abs(math.degrees(yaw_rate)) > TURNING_YAW_RATE_DEG_S:
        north = metrics.stroboscopic(t, data.position[win, 1], frequency, float(t[0]))
        east = metrics.stroboscopic(t, data.position[win, 0], frequency, float(t[0]))
        circle = metrics.fit_circle(north, east)
        truth['turning_radius_m'] = circle.radius
        truth['turning_radius_body_lengths'] = circle.radius / params.rigid_body.length
    out['ground_truth'] = truth
    sensors: dict[str, Any] = {}
    pwin = _window(data.pressure_t, low, high)
    if np.count_nonzero(pwin) > 2:
        env = params.environment
        depth = env.depth_from_pressure(data.pressure[pwin])
        sensors['diving_velocity_m_s'] = float(np.polyfit(data.pressure_t[pwin], depth, 1)[0])
    iwin = _window(data.imu_t, low, high)
    if np.count_nonzero(iwin) > 2:
        sensors['turn_rate_deg_s'] = math.degrees(float(np.mean(data.imu_rate[iwin])))
        sensors['heading_rate_deg_s'] = math.degrees(float(np.polyfit(data.imu_t[iwin], data.imu_yaw[iwin], 1)[0]))
    out['sensors'] = sensors
    return out


def analyze(bag: Path, params: SharkParameters, settle: float = 10.0, split: bool = True) -> dict[str, Any]:
    """Every segment of one bag; one segment only without ``split`` (an autopilot commands every tick)."""
    data = load(bag)
    if not split:
        data.commands = data.commands[:1]
    end = float(data.odom_t[-1])
    bounds = [(c[0], c) for c in data.commands if c[0] < end] or [(float(data.odom_t[0]), (0.0, 0.0, 0.0, 0.0, False))]
    segments = []
    for i, (start, command) in enumerate(bounds):
        stop = bounds[i + 1][0] if i + 1 < len(bounds) else end
        _, frequency, offset, fin, enable = command
        result = segment_metrics(data, start, stop, frequency if enable else 0.0, settle, params)
        result['command'] = {'frequency_hz': frequency, 'offset_deg': math.degrees(offset),
                             'pectoral_fin_angle_deg': math.degrees(fin), 'enable': enable}
        segments.append(result)
    return {'bag': str(bag), 'duration_s': end - float(data.odom_t[0]), 'segments': segments,
            'collisions': data.collisions, 'battery': battery_use(data),
            'failsafe': [{'stamp_s': t, 'state': state, 'causes': causes, 'reason': reason}
                         for t, state, causes, reason in data.failsafe],
            'terrain': None if data.terrain is None else json.loads(data.terrain.to_json()), '_data': data}


def battery_use(data: BagData) -> dict[str, float] | None:
    """Energy (J, the trapezoid of voltage x current) and charge (A h) the run took from the battery."""
    if data.battery.shape[0] < 2:
        return None
    t, voltage, current, charge = data.battery.T
    # BatteryState's current is negative while discharging.
    power = voltage * np.maximum(-current, 0.0)
    return {'energy_used_j': float(np.trapezoid(power, t)), 'charge_used_ah': float(charge[0] - charge[-1]),
            'final_voltage_v': float(voltage[-1])}


def terrain_window(spec: TerrainSpec, position: FloatArray) -> tuple[HeightMap, FloatArray, FloatArray, FloatArray]:
    """The seabed under a path (N, 3, ENU) with a margin: the map, east and north axes (m), depth grid (m)."""
    hmap = load_terrain(spec)
    low = position[:, :2].min(axis=0) - TERRAIN_MARGIN_M
    high = position[:, :2].max(axis=0) + TERRAIN_MARGIN_M
    step = max(hmap.resolution, float(np.max(high - low)) / 600.0)
    east = np.arange(low[0], high[0] + step, step)
    north = np.arange(low[1], high[1] + step, step)
    grid = hmap.depth_enu(east[None, :], north[:, None])
    return hmap, east, north, grid


def plot_terrain(result: dict[str, Any], path: Path) -> bool:
    """The path from above over the seabed's depth, and its depth over the seabed under it; False if no terrain."""
    data: BagData = result['_data']
    if data.terrain is None:
        return False
    import matplotlib  # noqa: PLC0415

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    hmap, east, north, grid = terrain_window(data.terrain, data.position)
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={'width_ratios': [1.2, 1]})
    image = top.pcolormesh(east, north, grid, cmap='viridis', shading='auto')
    fig.colorbar(image, ax=top, label='seabed depth (m)')
    top.plot(data.position[:, 0], data.position[:, 1], 'w-', lw=1.2, label='path')
    top.plot(data.position[0, 0], data.position[0, 1], 'wo', ms=5)
    top.set(xlabel='east (m)', ylabel='north (m)', aspect='equal',
            title=f'path over the seabed ({data.terrain.kind.value}, {result["collisions"]} collisions)')
    seabed = hmap.depth_enu(data.position[:, 0], data.position[:, 1])
    side.fill_between(data.odom_t, seabed, float(np.max(seabed)) + 1.0, color='tan', label='seabed under the CG')
    side.plot(data.odom_t, -data.position[:, 2], label='depth of the CG')
    for t, state, _, reason in data.failsafe:
        if state:
            side.axvline(t, color='r', lw=0.8, label=reason.split(';')[0])
    side.invert_yaxis()
    side.set(xlabel='time (s)', ylabel='depth (m)', title='depth over the seabed')
    side.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def plot_run(result: dict[str, Any], path: Path, params: SharkParameters) -> None:
    """Path in 3-D and from above, speed, depth and attitude over time."""
    import matplotlib  # noqa: PLC0415 - slow to import; plotting only

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    data: BagData = result['_data']
    fig = plt.figure(figsize=(11, 8))
    ax = fig.add_subplot(2, 2, 1, projection='3d')
    ax.plot(data.position[:, 0], data.position[:, 1], data.position[:, 2])
    ax.set(xlabel='east (m)', ylabel='north (m)', zlabel='up (m)', title='path')
    ax = fig.add_subplot(2, 2, 2)
    ax.plot(data.position[:, 0], data.position[:, 1])
    ax.set(xlabel='east (m)', ylabel='north (m)', title='path from above', aspect='equal')
    ax = fig.add_subplot(2, 2, 3)
    ax.plot(data.odom_t, np.hypot(data.velocity[:, 0], data.velocity[:, 1]), lw=0.6, label='speed (m/s)')
    ax.plot(data.odom_t, -data.position[:, 2], label='depth, truth (m)')
    if data.pressure.size:
        env = params.environment
        ax.plot(data.pressure_t, env.depth_from_pressure(data.pressure), '--',
                label='depth from pressure (m)')
    for start, *_ in data.commands:
        ax.axvline(start, color='k', lw=0.4)
    ax.set(xlabel='time (s)', title='speed and depth')
    ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 2, 4)
    for i, name in enumerate(('roll', 'pitch')):
        ax.plot(data.odom_t, np.degrees(data.attitude[:, i]), label=f'{name} (deg)')
    ax.plot(data.odom_t, np.degrees(data.yaw_rate), lw=0.6, label='yaw rate (deg/s)')
    ax.set(xlabel='time (s)', title='attitude')
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_sweep(results: list[dict[str, Any]], path: Path) -> str | None:
    """Each bag's last segment against the one command field that varies; returns that field."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    last = [r['segments'][-1] for r in results if 'ground_truth' in r['segments'][-1]]
    swept = next((k for k in ('frequency_hz', 'offset_deg', 'pectoral_fin_angle_deg')
                  if len({s['command'][k] for s in last}) > 1), None)
    if swept is None:
        return None
    last.sort(key=lambda s: s['command'][swept])
    x = [s['command'][swept] for s in last]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for ax, key, label in zip(axes, ('mean_speed_m_s', 'yaw_rate_deg_s', 'diving_velocity_m_s'),
                              ('mean speed (m/s)', 'yaw rate (deg/s)', 'diving velocity (m/s)'), strict=True):
        ax.plot(x, [s['ground_truth'][key] for s in last], 'o-')
        ax.set(xlabel=swept, ylabel=label)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return swept


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    parser = argparse.ArgumentParser(prog='shark-analyze', description=__doc__.splitlines()[0])
    parser.add_argument('bags', type=Path, nargs='+', help='bag folders')
    parser.add_argument('--out', type=Path, default=Path('out/analysis'), help='output folder')
    parser.add_argument('--settle', type=float, default=10.0, help='seconds skipped at each segment start')
    add_robot_parameters_argument(parser)
    args = parser.parse_args(argv)
    try:
        params = load_parameter_files(args.params)
    except (ParameterError, OSError) as err:
        print(f'shark-analyze: {err}', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    results = []
    try:
        for bag in args.bags:
            flown = survey.load_survey(bag)
            result = analyze(bag, params, args.settle, split=flown is None)
            plot_run(result, args.out / f'{bag.name}.png', params)
            plot_terrain(result, args.out / f'{bag.name}_terrain.png')
            if flown is not None:
                result['survey'], lines = survey.report(flown, params)
                survey.plot_survey(flown, params, args.out / f'{bag.name}_survey.png')
                print('\n'.join(lines), flush=True)
            results.append(result)
            print(f'{bag}: {len(result["segments"])} segments, {result["duration_s"]:.1f} s', flush=True)
    except (BagError, TerrainError) as err:
        print(f'shark-analyze: {err}', file=sys.stderr)
        return 2
    swept = plot_sweep(results, args.out / 'sweep.png') if len(results) > 1 else None
    document = {'bags': [finite_or_none({k: v for k, v in r.items() if k != '_data'}) for r in results],
                'swept': swept}
    (args.out / 'analysis.json').write_text(json.dumps(document, indent=2), encoding='utf-8')
    print(f'wrote {args.out}/analysis.json and plots in {args.out}/ in {time.monotonic() - start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
