"""A survey's figures and plot from its bag: the same figures survey_node prints, recomputed.

The bag carries the plan (``/survey/plan``, JSON), the path the autopilot was given
(``/autopilot/path``, whose stamp is the survey's start), ground truth (``/odom``),
the seabed (``/sim/terrain``) and the battery (``/battery/state``); the figures come
from :func:`shark_sim.survey.assess` on the odometry from the start on, as the node
computes them from the odometry it received.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader

from shark_bag.columns import decode_columns
from shark_bag.errors import BagError
from shark_description.parameters import SharkParameters
from shark_sim.survey import SurveyFigures, SurveyPlan, assess, clearance, finished_at, on_lanes, summary
from shark_sim.terrain import HeightMap, TerrainSpec, load_terrain
from shark_types import typestore

FloatArray = NDArray[np.float64]
TOPICS = {'/survey/plan': 'std_msgs/msg/String', '/autopilot/path': 'nav_msgs/msg/Path',
          '/odom': 'nav_msgs/msg/Odometry', '/sim/terrain': 'std_msgs/msg/String',
          '/battery/state': 'sensor_msgs/msg/BatteryState'}
_ODOM = ('header.stamp.sec', 'header.stamp.nanosec', 'pose.pose.position.x', 'pose.pose.position.y',
         'pose.pose.position.z', 'pose.pose.orientation.x', 'pose.pose.orientation.y', 'pose.pose.orientation.z',
         'pose.pose.orientation.w')
MARGIN_M = 8.0  # of seabed drawn around the path


@dataclass(frozen=True)
class SurveyRun:
    """What a survey bag holds, from the survey's start on: times (s), ENU positions, quaternions, the rest."""

    plan: SurveyPlan
    start: float
    t: FloatArray
    position: FloatArray  # (N, 3) ENU, m
    quaternion: FloatArray  # (N, 4) x, y, z, w
    seabed: HeightMap | None
    seabed_name: str
    battery: FloatArray  # (M, 3) stamp s, voltage V, current A (negative discharging)


def _stamp(msg: Any) -> float:
    return float(msg.header.stamp.sec) + float(msg.header.stamp.nanosec) * 1e-9


def load_survey(bag: Path) -> SurveyRun | None:
    """The survey in ``bag``, or None if it holds no survey plan."""
    store = typestore()

    def decode(topic: str, raw: bytes) -> Any:
        return store.deserialize_cdr(raw, TOPICS[topic])

    raws: dict[str, list[bytes]] = {topic: [] for topic in TOPICS}
    try:
        with Reader(bag) as reader:
            wanted = [c for c in reader.connections if c.topic in TOPICS and c.msgtype == TOPICS[c.topic]]
            if not any(c.topic == '/survey/plan' for c in wanted):
                return None
            for connection, _, raw in reader.messages(connections=wanted):
                raws[connection.topic].append(raw)
    except Exception as err:  # rosbags raises its own error kinds for unreadable bags
        raise BagError(f'{bag}: cannot read the bag: {err}') from err
    if not raws['/survey/plan'] or not raws['/autopilot/path']:
        return None
    plan = SurveyPlan.from_json(decode('/survey/plan', raws['/survey/plan'][-1]).data)
    start = _stamp(decode('/autopilot/path', raws['/autopilot/path'][0]))
    odom = decode_columns(store, TOPICS['/odom'], raws['/odom'], _ODOM)
    t = odom['header.stamp.sec'].astype(np.float64) + odom['header.stamp.nanosec'] * 1e-9
    position = np.column_stack([odom[f'pose.pose.position.{a}'] for a in 'xyz'])
    keep = t >= start
    # The node stops at the first sample past the area after the last lane; the bag runs on a little.
    end = finished_at(plan, position[keep][:, [1, 0]])
    stop = t[keep][end] if end is not None else math.inf
    keep &= t <= stop
    seabed, name = None, 'a seabed not known to the survey (no sim/terrain)'
    if raws['/sim/terrain']:
        spec = TerrainSpec.from_json(decode('/sim/terrain', raws['/sim/terrain'][-1]).data)
        seabed = load_terrain(spec)
        name = f'the {spec.kind.value} seabed' + (f' (seed {spec.seed})' if spec.kind.value == 'reef' else '')
    battery = [decode('/battery/state', raw) for raw in raws['/battery/state']]
    return SurveyRun(
        plan=plan, start=start, t=t[keep],
        position=position[keep],
        quaternion=np.column_stack([odom[f'pose.pose.orientation.{a}'] for a in 'xyzw'])[keep],
        seabed=seabed, seabed_name=name,
        battery=np.array([(_stamp(m), m.voltage, m.current) for m in battery if start <= _stamp(m) <= stop],
                         dtype=np.float64).reshape(-1, 3))


def energy(battery: FloatArray) -> float:
    """Energy (J) the battery gave over its samples (stamp, voltage, current negative discharging); NaN under two."""
    if battery.shape[0] < 2:
        return math.nan
    t, voltage, current = battery.T
    return float(np.trapezoid(voltage * np.maximum(-current, 0.0), t))


def heights(run: SurveyRun, params: SharkParameters) -> FloatArray | None:
    """The echo sounder's true clearance over the seabed at each sample, m; None without the seabed."""
    if run.seabed is None:
        return None
    sonar = params.altimeter
    return clearance(run.seabed, run.position, run.quaternion, sonar.x, sonar.z)


def figures(run: SurveyRun, params: SharkParameters) -> SurveyFigures:
    """The survey's figures, as survey_node computes them."""
    return assess(run.plan, run.position[:, [1, 0]], heights(run, params), energy(run.battery))


def report(run: SurveyRun, params: SharkParameters) -> tuple[dict[str, Any], list[str]]:
    """The figures for the JSON, and the node's summary lines."""
    result = figures(run, params)
    document = {'plan': run.plan.to_json(), 'start_s': run.start,
                'altitude_error_rms_m': result.altitude_rms, 'cross_track_error_rms_m': result.cross_track_rms,
                'coverage': result.coverage, 'energy_used_j': result.energy, 'samples': result.samples,
                'lanes_flown': result.lanes_flown}
    return document, summary(run.plan, result, run.seabed_name, 'battery/state')


def plot_survey(run: SurveyRun, params: SharkParameters, path: Path) -> None:
    """The track over the seabed with the lanes and the area, and the altitude and cross-track errors over time."""
    import matplotlib  # noqa: PLC0415 - slow to import; plotting only

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    plan = run.plan
    fig, (top, side) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={'width_ratios': [1.1, 1]})
    planned = np.array([(plan.origin_north, plan.origin_east), *plan.waypoints()])
    corners = plan.area()
    points = np.vstack([run.position[:, [1, 0]], planned, corners])
    low, high = points.min(axis=0) - MARGIN_M, points.max(axis=0) + MARGIN_M
    if run.seabed is not None:
        step = max(run.seabed.resolution, float(np.max(high - low)) / 500.0)
        north = np.arange(low[0], high[0] + step, step)
        east = np.arange(low[1], high[1] + step, step)
        grid = run.seabed.depth_ned(north[:, None], east[None, :])
        image = top.pcolormesh(east, north, grid, cmap='viridis_r', shading='auto')
        fig.colorbar(image, ax=top, label='seabed depth (m)')
    ring = np.vstack([corners, corners[:1]])
    top.plot(ring[:, 1], ring[:, 0], 'w--', lw=1.0, label='surveyed area')
    top.plot(planned[:, 1], planned[:, 0], 'k:', lw=1.0, label='planned path')
    for start, end in plan.lane_lines():
        top.plot([start[1], end[1]], [start[0], end[0]], 'k-', lw=0.6)
    top.plot(run.position[:, 0], run.position[:, 1], 'r-', lw=1.2, label='true track')
    top.set(xlabel='east (m)', ylabel='north (m)', aspect='equal', title=f'survey over {run.seabed_name}')
    top.legend(fontsize=8, loc='lower right')
    lane, cross = on_lanes(plan, run.position[:, [1, 0]])
    inside = lane >= 0
    side.plot(run.t[inside], cross[inside], '.', ms=1.5, label='cross-track error (m)')
    height = heights(run, params)
    if height is not None:
        side.plot(run.t[inside], height[inside] - plan.altitude, '.', ms=1.5, label='altitude error (m)')
    result = figures(run, params)
    side.set(xlabel='time (s)', ylabel='m', title=f'on the lanes: cross-track RMS {result.cross_track_rms:.2f} m, '
             f'altitude RMS {result.altitude_rms:.2f} m')
    side.grid(alpha=0.3)
    side.legend(fontsize=8, markerscale=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
