"""The survey: a lawnmower plan over a rectangle, and the figures that judge how it was flown.

Pure core (no ROS), shared by the survey node (which flies the plan through the
autopilot and prints the figures) and the bag analysis (which recomputes them from
the bag: the plan is in it as JSON on ``survey/plan``).

The plan, in the model's NED frame: ``lanes`` parallel lanes of ``leg_length`` m,
``spacing`` m apart, the first one starting ``run_in`` m ahead of the origin along
``heading``, the others stepping to starboard (``side`` +1) or port (-1), flown
alternately there and back. Each lane begins ``run_in`` m before the surveyed area,
so the robot has finished the turn from the lane before and converged on the line
when the area begins: the turn takes a loop of about 15 m diameter at 1 m/s, wider
than the lanes are apart.

The figures, each over the samples inside the surveyed area on a lane (the turns
are outside it):

- cross-track error RMS: the true position's distance from the lane's line;
- altitude error RMS: the true clearance of the echo sounder above the seabed
  straight below it, less the altitude setpoint (the height map's, where known);
- coverage: the share of the area within half a swath of the true track (a
  downward camera's footprint, ``swath_width``);
- energy: what the battery gave over the run, where the bag has it.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from shark_sim.terrain import HeightMap

FloatArray = NDArray[np.float64]
COVERAGE_CELL = 0.25  # m: the grid the coverage is counted on


@dataclass(frozen=True)
class SurveyPlan:
    """A lawnmower survey (NED, m and rad).

    Attributes:
        origin_north: Where the first lane's run-in starts, m north.
        origin_east: And m east.
        heading: Direction of the first lane, psi (clockwise from north), rad.
        lanes: How many lanes.
        leg_length: Length of each lane inside the surveyed area, m.
        spacing: Distance between lanes, m.
        run_in: Straight run before the area on each lane, m.
        side: +1 lanes step to starboard of the first, -1 to port.
        altitude: Altitude setpoint, m.
        speed: Speed setpoint, m/s.
        swath_width: Width of seabed imaged along the track, m.

    """

    origin_north: float = 0.0
    origin_east: float = 0.0
    heading: float = 0.0
    lanes: int = 3
    leg_length: float = 20.0
    spacing: float = 8.0
    run_in: float = 20.0
    side: int = 1
    altitude: float = 2.0
    speed: float = 1.0
    swath_width: float = 2.0

    def __post_init__(self) -> None:
        if self.lanes < 1:
            msg = f'lanes: {self.lanes}, need at least 1'
            raise ValueError(msg)
        for name in ('leg_length', 'spacing', 'run_in', 'altitude', 'speed', 'swath_width'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                msg = f'{name}: {value}, must be positive and finite'
                raise ValueError(msg)
        if self.side not in (1, -1):
            msg = f'side: {self.side}, must be +1 (starboard) or -1 (port)'
            raise ValueError(msg)

    def _frame(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Origin, along-lane unit vector and across (toward the later lanes) unit vector, (north, east)."""
        along = np.array([math.cos(self.heading), math.sin(self.heading)])
        across = self.side * np.array([-along[1], along[0]])
        return np.array([self.origin_north, self.origin_east]), along, across

    def lane_lines(self) -> list[tuple[FloatArray, FloatArray]]:
        """Each lane's stretch inside the area, (start, end) in flying order, (north, east) m."""
        origin, along, across = self._frame()
        lines = []
        for i in range(self.lanes):
            near = origin + along * self.run_in + across * self.spacing * i
            far = near + along * self.leg_length
            lines.append((near, far) if i % 2 == 0 else (far, near))
        return lines

    def waypoints(self) -> list[tuple[float, float]]:
        """The path to fly, (north, east) m: each lane from its run-in to the area's far side."""
        _, along, _ = self._frame()
        points: list[tuple[float, float]] = []
        for i, (start, end) in enumerate(self.lane_lines()):
            direction = along if i % 2 == 0 else -along
            run_in = start - direction * self.run_in
            if i > 0:  # the first run-in starts at the origin, where the robot is
                points.append((float(run_in[0]), float(run_in[1])))
            points.append((float(end[0]), float(end[1])))
        return points

    def area(self) -> FloatArray:
        """The surveyed rectangle's corners (4, 2), (north, east) m, half a lane spacing beyond the outer lanes."""
        origin, along, across = self._frame()
        near = origin + along * self.run_in - across * self.spacing / 2.0
        width = across * self.spacing * self.lanes
        length = along * self.leg_length
        return np.array([near, near + length, near + length + width, near + width])

    def to_json(self) -> str:
        """The plan as JSON (``survey/plan``)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> SurveyPlan:
        """A plan from :meth:`to_json`'s text."""
        return cls(**json.loads(text))


@dataclass(frozen=True)
class SurveyFigures:
    """How a survey went.

    Attributes:
        cross_track_rms: Cross-track error RMS on the lanes inside the area, m.
        altitude_rms: Altitude error RMS there, m; NaN without the seabed.
        coverage: Share of the area within half a swath of the track, 0..1.
        energy: Energy the battery gave over the run, J; NaN without a battery.
        samples: How many samples the lanes' figures rest on.
        lanes_flown: Lanes with samples inside the area.

    """

    cross_track_rms: float
    altitude_rms: float
    coverage: float
    energy: float
    samples: int
    lanes_flown: int


def on_lanes(plan: SurveyPlan, position: FloatArray) -> tuple[NDArray[np.int64], FloatArray]:
    """For each position (N, 2) (north, east): its lane (-1 outside the area) and its cross-track error, m."""
    origin, along, across = plan._frame()
    relative = position - (origin + along * plan.run_in)
    s = relative @ along
    c = relative @ across
    lane = np.rint(c / plan.spacing).astype(np.int64)
    inside = (s >= 0.0) & (s <= plan.leg_length) & (lane >= 0) & (lane < plan.lanes)
    return np.where(inside, lane, -1), c - lane * plan.spacing


def finished_at(plan: SurveyPlan, position: FloatArray) -> int | None:
    """Index of the first position (N, 2) out of the area after one on the last lane: where the survey ends."""
    lane, _ = on_lanes(plan, position)
    last = np.nonzero(lane == plan.lanes - 1)[0]
    if last.size == 0:
        return None
    after = np.nonzero(lane[last[0]:] < 0)[0]
    return int(last[0] + after[0]) if after.size else None


def coverage(plan: SurveyPlan, track: FloatArray) -> float:
    """Share of the area's cells within half a swath of any of the track's points (N, 2), (north, east)."""
    origin, along, across = plan._frame()
    start = origin + along * plan.run_in - across * plan.spacing / 2.0
    s_cells = np.arange(COVERAGE_CELL / 2.0, plan.leg_length, COVERAGE_CELL)
    c_cells = np.arange(COVERAGE_CELL / 2.0, plan.spacing * plan.lanes, COVERAGE_CELL)
    if track.shape[0] == 0:
        return 0.0
    relative = track - start
    s_track, c_track = relative @ along, relative @ across
    # Thin the track to a point every tenth of the swath: closer points add nothing to the footprint.
    travelled = np.concatenate([[0.0], np.hypot(np.diff(s_track), np.diff(c_track)).cumsum()])
    bins = np.floor(travelled / (plan.swath_width / 10.0))
    keep = np.concatenate([[True], np.diff(bins) != 0])
    points = np.column_stack([s_track, c_track])[keep]
    seen = np.zeros((s_cells.size, c_cells.size), dtype=bool)
    radius2 = (plan.swath_width / 2.0) ** 2
    for point in points:
        rows = (s_cells - point[0]) ** 2
        cols = (c_cells - point[1]) ** 2
        seen |= rows[:, None] + cols[None, :] <= radius2
    return float(seen.mean())


def assess(plan: SurveyPlan, position: FloatArray, clearance: FloatArray | None, energy: float) -> SurveyFigures:
    """The figures of a flown survey.

    Args:
        plan: What was to be flown.
        position: True positions (N, 2), (north, east) m, in time order.
        clearance: True height of the echo sounder above the seabed straight below it (N,), m; None
            where the seabed is not known.
        energy: Energy the battery gave over the run, J (NaN if unknown).

    """
    lane, cross = on_lanes(plan, position)
    inside = lane >= 0
    samples = int(np.count_nonzero(inside))
    cross_rms = float(np.sqrt(np.mean(cross[inside] ** 2))) if samples else math.nan
    altitude_rms = math.nan
    if clearance is not None and samples:
        altitude_rms = float(np.sqrt(np.mean((clearance[inside] - plan.altitude) ** 2)))
    return SurveyFigures(cross_track_rms=cross_rms, altitude_rms=altitude_rms,
                         coverage=coverage(plan, position[inside]), energy=energy, samples=samples,
                         lanes_flown=len(set(lane[inside].tolist())))


def summary(plan: SurveyPlan, figures: SurveyFigures, seabed: str, energy_source: str) -> list[str]:
    """The survey's figures as lines of text."""
    energy = ('not known (no battery/state)' if not math.isfinite(figures.energy)
              else f'{figures.energy:.0f} J ({energy_source})')
    altitude = ('not known (no seabed)' if not math.isfinite(figures.altitude_rms)
                else f'{figures.altitude_rms:.3f} m (true clearance under the echo sounder)')
    return [
        f'survey summary ({plan.lanes} lanes of {plan.leg_length:g} m, {plan.spacing:g} m apart, at '
        f'{plan.altitude:g} m altitude and {plan.speed:g} m/s, over {seabed}; on the lanes inside the area, '
        f'{figures.lanes_flown} lanes, {figures.samples} samples):',
        f'  altitude error RMS   {altitude}',
        f'  cross-track error RMS {figures.cross_track_rms:.3f} m',
        f'  coverage             {100.0 * figures.coverage:.1f} % of the {plan.leg_length:g} x '
        f'{plan.spacing * plan.lanes:g} m area ({plan.swath_width:g} m swath)',
        f'  energy used          {energy}',
    ]


def clearance(seabed: HeightMap, position: FloatArray, quaternion: FloatArray, x: float, z: float) -> FloatArray:
    """Height (N,) of the body point (x, z) FRD, m (the echo sounder), above the seabed straight below it.

    Args:
        seabed: The height map.
        position: The CG's positions (N, 3), ENU m (odom).
        quaternion: The orientations (N, 4), ENU<-FLU, (x, y, z, w).
        x: The point's position forward of the CG, m.
        z: And below it, m.

    """
    qx, qy, qz, qw = quaternion.T
    # Rows of R_enu_flu times the point in FLU, (x, 0, -z).
    east = position[:, 0] + (1.0 - 2.0 * (qy * qy + qz * qz)) * x - 2.0 * (qx * qz + qw * qy) * z
    north = position[:, 1] + 2.0 * (qx * qy + qw * qz) * x - 2.0 * (qy * qz - qw * qx) * z
    up = position[:, 2] + 2.0 * (qx * qz - qw * qy) * x - (1.0 - 2.0 * (qx * qx + qy * qy)) * z
    height: FloatArray = np.asarray(seabed.depth_ned(north, east), dtype=np.float64) + up
    return height
