"""The autopilot's control laws: depth, altitude and heading hold, speed, waypoints, dead reckoning.

Pure core (no ROS): the node (``autopilot_node``) feeds it sensor readings and asks
for a command at its own rate. Everything here is in the model's NED/FRD frames
(depth positive down, heading psi clockwise from north, pitch theta positive nose
up); the node converts REP-103 messages once at its boundary.

The loops, all on the sensors alone:

- Speed: open loop through the gait frequency. There is no speed sensor on the
  robot, so the commanded speed is turned into a frequency through the calibrated
  speed/frequency relation of the gait law (:class:`SpeedMap`).
- Heading: PID on the wrapped heading error from the IMU's orientation (or the
  tilt-compensated magnetometer), with the gyro's yaw rate as the derivative,
  into the gait offset (a positive offset turns to port, i.e. lowers psi).
- Depth: a cascade. The depth error and the depth rate (an alpha-beta filter on
  the pressure depth) give a pitch reference; the pitch error and the gyro's pitch
  rate give the pectoral fin angle (positive dives). The depth loop's integral
  goes to the barycenter weight, which carries the steady trim so the fins stay
  near their zero-lift angle.
- Altitude: the echo sounder's range plus the depth gives the seabed's depth
  under the robot; filtered, it turns an altitude setpoint into a depth reference
  for the depth loop. A ping with no echo (inf, NaN) is skipped.
- Waypoints: line-of-sight guidance along the segments of a path, from a
  dead-reckoned position: speed from the speed map through a first-order surge lag,
  heading from the IMU. This drifts: without a velocity or position sensor (no DVL,
  no acoustic positioning) nothing bounds the error; the model has no currents, so
  what remains is the speed map's error, the sway in turns and the heading noise.

Every integrator stops integrating while its output is saturated in the direction
that would deepen the saturation (conditional integration), so nothing winds up.
Gains are scheduled on the estimated speed: fin and tail authority grow with the
square of the flow speed, so the gains are set for ``nominal_speed`` and scaled by
``(nominal_speed / speed)^2`` within ``[1/4, 4]``.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import Enum

from shark_description.parameters import PectoralFins

# The window the heading is averaged over: one tail-beat period, within these bounds, s.
MIN_BEAT_WINDOW = 0.25
MAX_BEAT_WINDOW = 5.0
# The loops' rate, Hz: the node's default update_rate (a lockstepped simulator holds at each of its ticks).
UPDATE_RATE = 20.0


# The gait law's steady straight-ahead speed at each frequency: the batch model (shark_sim.batch,
# Actuation.SERVO, 6-DOF, fins at their 5.6 deg trim, weight centred), the mean of |(u, v)| over
# 50..80 s from rest. tests/shark_sim/test_closed_loop.py checks these against the model.
SPEED_MAP_FREQUENCIES = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)  # Hz
SPEED_MAP_SPEEDS = (0.1585, 0.3674, 0.5768, 0.7868, 0.9983, 1.2125)  # m/s
# From the same runs: the surge reaches 63 % of its steady speed in 2.9 s (1.2 Hz) to 4.9 s (0.6 Hz).
SPEED_TIME_CONSTANT = 4.0  # s
# And with an 8 deg offset: 3 % (0.6 Hz) to 7 % (1.2 Hz) slower per 0.0195 rad^2, about 4.5 per rad^2.
SPEED_OFFSET_LOSS = 4.5  # 1/rad^2
# And in those turns the sway v is -0.39 r (1.2 Hz) to -0.46 r (0.6 Hz) at 8 deg of offset: the pivot
# point sits about 0.42 m ahead of the CG.
SWAY_PER_YAW_RATE = 0.42  # m/rad
# The fins' drag slows the shark: at 1.0 Hz the batch model swims 0.66 m/s at -15 deg and 0.44 m/s at
# -30 deg (0.998 at the trim); with the paper's drag fit C_D(a) that is a hull drag of about 0.14 in the
# fins' coefficient units (0.12 to 0.15 from the -30, -15 and +30 deg cases).
FIN_DRAG_SHARE = 0.14


@dataclass(frozen=True)
class SensorGrid:
    """When a simulator's samples of one sensor go out: stamped every ``period_ns`` from 0, sent ``latency_ns`` later.

    In a lockstepped free run the autopilot's tick at t waits until it holds every sample
    sent by t: samples of different topics may arrive in any order (DDS orders them per
    writer only), and a tick run on whichever happened to be there would make the run
    depend on the machine's load.
    """

    period_ns: int
    latency_ns: int

    @classmethod
    def of(cls, rate: float, latency: float) -> SensorGrid:
        """The grid of a sensor with ``rate`` (Hz) and ``latency`` (s)."""
        return cls(round(1e9 / rate), round(latency * 1e9))

    def last_sent(self, t_ns: int) -> int | None:
        """Stamp (ns) of the last sample sent by ``t_ns`` (ns), None before the first."""
        if t_ns < self.latency_ns:
            return None
        return (t_ns - self.latency_ns) // self.period_ns * self.period_ns


class Mode(Enum):
    """What the vertical setpoint's value means (the values of AutopilotSetpoint's MODE_ constants)."""

    DEPTH = 0
    ALTITUDE = 1


@dataclass(frozen=True)
class Setpoint:
    """A setpoint: vertical mode and value (m), heading (psi, rad, NED), speed (m/s through the water)."""

    mode: Mode
    value: float
    heading: float
    speed: float


@dataclass(frozen=True)
class Limits:
    """What the actuators and the mission allow.

    Attributes:
        max_frequency: Tail-beat frequency limit, Hz.
        max_offset: Gait offset limit, rad.
        max_fin: Pectoral fin angle limit, rad.
        travel: Barycenter weight travel either side of neutral, m.
        max_speed: Speed the gait reaches at ``max_frequency``, m/s.
        max_depth: Deepest depth setpoint accepted, m.
        min_altitude: Lowest altitude setpoint accepted (the echo sounder's minimum range), m.
        max_altitude: Highest altitude setpoint accepted (its maximum range), m.

    """

    max_frequency: float
    max_offset: float
    max_fin: float
    travel: float
    max_speed: float
    max_depth: float
    min_altitude: float
    max_altitude: float


def setpoint_error(setpoint: Setpoint, limits: Limits) -> str | None:
    """Why a setpoint is refused (field, value and limit), or None if it is valid."""
    for name, value in (('value', setpoint.value), ('heading', setpoint.heading), ('speed', setpoint.speed)):
        if not math.isfinite(value):
            return f'{name} is {value}'
    if setpoint.mode is Mode.DEPTH and not 0.0 <= setpoint.value <= limits.max_depth:
        return f'value {setpoint.value:g} m (depth) outside [0, {limits.max_depth:g}] m'
    if setpoint.mode is Mode.ALTITUDE and not limits.min_altitude <= setpoint.value <= limits.max_altitude:
        return (f'value {setpoint.value:g} m (altitude) outside [{limits.min_altitude:g}, '
                f'{limits.max_altitude:g}] m (the echo sounder\'s range)')
    if not 0.0 <= setpoint.speed <= limits.max_speed:
        return f'speed {setpoint.speed:g} m/s outside [0, {limits.max_speed:.3f}] m/s (the gait at its top frequency)'
    return None


@dataclass(frozen=True)
class SpeedMap:
    """The gait law's steady speed at each frequency, straight ahead: piecewise linear, through (0, 0).

    Attributes:
        frequencies: Tail-beat frequencies, Hz, increasing, none zero.
        speeds: Steady surge speed at each, m/s, increasing.
        time_constant: The surge's first-order lag toward the steady speed, s.
        offset_loss: Fractional speed lost per rad^2 of gait offset (a bent tail swims slower).
        sway_per_yaw_rate: Sway speed outward per yaw rate in a turn, m/(rad): the turn's pivot point
            lies this far ahead of the CG, where the sway vanishes.
        fin_drag: The pectoral fins' drag coefficient fit (quadratic, linear, constant in the fin angle, rad).
        drag_share: The hull's drag in units of the fins' coefficient: a fin angle whose drag coefficient
            exceeds the trim's by dC slows the steady speed by sqrt(drag_share / (drag_share + dC)), as
            thrust equal to drag gives when drag goes with the square of the speed. Infinite: no effect.

    """

    frequencies: tuple[float, ...]
    speeds: tuple[float, ...]
    time_constant: float
    offset_loss: float
    sway_per_yaw_rate: float = 0.0
    fin_drag: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drag_share: float = math.inf

    def __post_init__(self) -> None:
        if len(self.frequencies) != len(self.speeds) or not self.frequencies:
            msg = (f'speed map: {len(self.frequencies)} frequencies and {len(self.speeds)} speeds; '
                   'need as many of each, at least one')
            raise ValueError(msg)
        for name, values in (('frequencies', self.frequencies), ('speeds', self.speeds)):
            points = (0.0, *values)
            if any(not math.isfinite(b) or b <= a for a, b in itertools.pairwise(points)):
                msg = f'speed map: {name} {list(values)} must be finite, positive and increasing'
                raise ValueError(msg)

    @property
    def max_speed(self) -> float:
        """Speed at the highest frequency of the map, m/s."""
        return self.speeds[-1]

    def speed(self, frequency: float) -> float:
        """Steady speed (m/s) at ``frequency`` (Hz), offset zero."""
        return _interpolate((0.0, *self.frequencies), (0.0, *self.speeds), frequency)

    def frequency(self, speed: float) -> float:
        """Frequency (Hz) whose steady speed is ``speed`` (m/s)."""
        return _interpolate((0.0, *self.speeds), (0.0, *self.frequencies), speed)

    def loss(self, offset: float, fin: float, trim: float) -> float:
        """Share of the straight, trimmed speed kept with this offset and fin angle (rad)."""
        c2, c1, c0 = self.fin_drag
        extra = (c2 * fin * fin + c1 * fin + c0) - (c2 * trim * trim + c1 * trim + c0)
        fins = math.sqrt(self.drag_share / max(self.drag_share + extra, 1e-9)) if math.isfinite(
            self.drag_share) else 1.0
        return max(1.0 - self.offset_loss * offset * offset, 0.0) * min(fins, 1.0)


def default_speed_map(fins: PectoralFins) -> SpeedMap:
    """The calibrated speed map above, with the robot's fin drag fit."""
    return SpeedMap(SPEED_MAP_FREQUENCIES, SPEED_MAP_SPEEDS, SPEED_TIME_CONSTANT, SPEED_OFFSET_LOSS,
                    SWAY_PER_YAW_RATE, (fins.drag_quadratic, fins.drag_linear, fins.drag_at_zero), FIN_DRAG_SHARE)


def _interpolate(xs: Sequence[float], ys: Sequence[float], x: float) -> float:
    """Piecewise-linear ``y(x)``, extended linearly past the last point."""
    i = min(max(bisect.bisect_right(xs, x) - 1, 0), len(xs) - 2)
    return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])


@dataclass(frozen=True)
class Gains:
    """The loops' gains, at ``nominal_speed``.

    Attributes:
        depth_p: Fin angle per metre of depth error, rad/m.
        depth_i: Fin angle per metre-second of depth error, rad/(m s).
        depth_d: Fin angle per m/s of depth rate, rad/(m/s).
        pitch_d: Fin angle per rad/s of pitch rate (nose up: more dive), rad/(rad/s).
        max_pitch: Pitch beyond which the fins push the nose back, rad.
        pitch_p: Fin angle per rad of pitch beyond ``max_pitch``, rad/rad.
        fin_range: The fins' travel either side of their trim, rad: beyond about 15 deg their drag
            slows the shark more than their lift adds (the batch model at 0.6 and 1.0 Hz); the
            weight moves in proportion, full travel at ``fin_range``.
        weight_time_constant: Low-pass on the weight's share of the demand, s.
        fin_trim: Fin angle with no pitch error: the fins' zero-lift angle, rad.
        heading_p: Offset per rad of heading error, rad/rad.
        heading_i: Offset per rad-second of heading error, rad/(rad s).
        heading_d: Offset per rad/s of yaw rate, rad/(rad/s).
        seabed_alpha: Alpha-beta filter on the seabed depth under the robot: position gain.
        seabed_beta: Alpha-beta filter on the seabed depth: rate gain (its rate feeds the depth loop forward).
        depth_filter_alpha: Alpha-beta filter on the depth: position gain.
        depth_filter_beta: Alpha-beta filter on the depth: rate gain.
        lookahead: Line-of-sight lookahead distance, m.
        acceptance_radius: A waypoint counts as reached within this distance, m.
        nominal_speed: Speed the gains are set for, m/s.

    """

    depth_p: float = 1.0
    depth_i: float = 0.05
    depth_d: float = 3.0
    pitch_d: float = 0.5
    max_pitch: float = math.radians(25.0)
    pitch_p: float = 2.0
    fin_range: float = math.radians(15.0)
    weight_time_constant: float = 2.0
    fin_trim: float = math.radians(5.6)
    heading_p: float = 2.0
    heading_i: float = 0.02
    heading_d: float = 3.0
    seabed_alpha: float = 0.5
    seabed_beta: float = 0.1
    depth_filter_alpha: float = 0.3
    depth_filter_beta: float = 0.03
    lookahead: float = 5.0
    acceptance_radius: float = 0.5
    nominal_speed: float = 1.0


@dataclass(frozen=True)
class Command:
    """What the autopilot sends: gait frequency (Hz), offset (rad), fin angle (rad), weight position (m)."""

    frequency: float
    offset: float
    fin_angle: float
    weight: float


@dataclass(frozen=True)
class Estimate:
    """The autopilot's view of the robot: dead-reckoned north, east (m), the depth, heading and speed.

    Attributes:
        north: Dead-reckoned position north of the start, m.
        east: Dead-reckoned position east of the start, m.
        depth: Filtered depth from pressure, m.
        depth_rate: Its rate, m/s (positive descending).
        heading: psi, rad.
        speed: Surge speed from the speed map and its lag, m/s.
        seabed: Depth of the seabed under the robot (depth plus range), m; NaN before the first echo.
        altitude: Last echo sounder range, m; NaN before the first echo.

    """

    north: float
    east: float
    depth: float
    depth_rate: float
    heading: float
    speed: float
    seabed: float
    altitude: float


def wrap(angle: float) -> float:
    """``angle`` (rad) wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


def _integrate(integral: float, rate: float, dt: float, output: float, limit: float) -> float:
    """Conditional integration: the integral moves unless the output sits at its limit and would go further."""
    if abs(output) >= limit and rate * output > 0.0:
        return integral
    return integral + rate * dt


def euler_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """NED/FRD Euler angles (phi, theta, psi), rad, of a REP-103 ENU<-FLU orientation quaternion."""
    # Rows of R_enu_flu that the NED/FRD angles need: R_ned_frd = P R_enu_flu Q with P swapping
    # x and y and negating z, Q negating y and z.
    r00 = 1.0 - 2.0 * (y * y + z * z)
    r10 = 2.0 * (x * y + w * z)
    r20 = 2.0 * (x * z - w * y)
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    # R_ned_frd[0, 0] = r10, [1, 0] = r00, [2, 0] = -r20, [2, 1] = r21, [2, 2] = r22.
    phi = math.atan2(r21, r22)
    theta = math.asin(max(-1.0, min(1.0, r20)))
    psi = math.atan2(r00, r10)
    return phi, theta, psi


def magnetic_heading(field_frd: tuple[float, float, float], phi: float, theta: float) -> float:
    """Tilt-compensated heading psi (rad) from the body magnetic field (FRD) and roll and pitch (rad).

    The field is rotated back to the level frame; its horizontal part points to
    magnetic north (the simulated field has no declination).
    """
    mx, my, mz = field_frd
    north = (mx * math.cos(theta) + my * math.sin(phi) * math.sin(theta)
             + mz * math.cos(phi) * math.sin(theta))
    east = my * math.cos(phi) - mz * math.sin(phi)
    return math.atan2(-east, north)


@dataclass(frozen=True)
class Leg:
    """Progress along a path: the segment from waypoint ``index - 1`` to ``index``, and the cross-track error (m)."""

    index: int
    cross_track: float
    done: bool


def cross_track(start: tuple[float, float], end: tuple[float, float],
                point: tuple[float, float]) -> tuple[float, float]:
    """Along-track distance from ``start`` and cross-track error (starboard positive) of ``point``, m (N, E)."""
    dn, de = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dn, de)
    if length == 0.0:
        return 0.0, 0.0
    pn, pe = point[0] - start[0], point[1] - start[1]
    along = (pn * dn + pe * de) / length
    cross = (pe * dn - pn * de) / length
    return along, cross


class Autopilot:
    """The loops' state: feed readings with the ``on_`` methods, take a command with :meth:`update`."""

    def __init__(self, gains: Gains, limits: Limits, speed_map: SpeedMap) -> None:
        self.gains = gains
        self._limits = limits
        self._speed_map = speed_map
        self._setpoint: Setpoint | None = None
        self._path: tuple[tuple[float, float], ...] = ()
        self._leg = 1
        self._path_done = False
        # Measurements.
        self._depth = math.nan
        self._depth_rate = 0.0
        self._depth_time: float | None = None
        self._phi = self._theta = self._psi = math.nan
        self._q = self._r = 0.0
        self._headings: deque[tuple[float, float, float]] = deque()  # (t, unwrapped psi, r)
        self._seabed = math.nan
        self._seabed_rate = 0.0
        self._altitude = math.nan
        self._range_time: float | None = None
        # Controller and estimator state.
        self._heading_integral = 0.0
        self._weight = 0.0
        self._depth_integral = 0.0
        self._north = self._east = 0.0
        self._speed = 0.0
        self._command = Command(0.0, 0.0, gains.fin_trim, 0.0)
        self._time: float | None = None

    # setpoints
    @property
    def setpoint(self) -> Setpoint | None:
        """The setpoint in force."""
        return self._setpoint

    def check(self, setpoint: Setpoint) -> str | None:
        """Why ``setpoint`` would be refused, or None."""
        return setpoint_error(setpoint, self._limits)

    def set_origin(self, north: float, east: float) -> None:
        """Start dead reckoning from (north, east), m."""
        self._north, self._east = north, east

    def set_setpoint(self, setpoint: Setpoint) -> str | None:
        """Take ``setpoint``; returns why it was refused (the last valid one stays), or None."""
        reason = setpoint_error(setpoint, self._limits)
        if reason is None:
            self._setpoint = setpoint
        return reason

    def set_path(self, waypoints: Sequence[tuple[float, float]]) -> str | None:
        """Follow ``waypoints`` (north, east, m) from the current position; empty cancels. Why refused, or None."""
        for i, (n, e) in enumerate(waypoints):
            if not (math.isfinite(n) and math.isfinite(e)):
                return f'waypoint {i} ({n}, {e}) is not finite'
        # The first leg runs from where the robot is now to the first waypoint.
        self._path = ((self._north, self._east), *((float(n), float(e)) for n, e in waypoints))
        self._leg = 1
        self._path_done = not waypoints
        return None

    @property
    def leg(self) -> Leg:
        """Where along the path the autopilot is (index 0 and done without a path)."""
        if len(self._path) < 2:
            return Leg(0, 0.0, True)
        index = min(self._leg, len(self._path) - 1)
        _, cross = cross_track(self._path[index - 1], self._path[index], (self._north, self._east))
        return Leg(index - 1, cross, self._path_done)

    # readings
    def on_depth(self, t: float, depth: float) -> None:
        """A depth (m) from the pressure sensor, taken at ``t`` (s)."""
        if not math.isfinite(depth):
            return
        if self._depth_time is None or not math.isfinite(self._depth):
            self._depth, self._depth_rate, self._depth_time = depth, 0.0, t
            return
        dt = t - self._depth_time
        if dt <= 0.0:
            return
        predicted = self._depth + self._depth_rate * dt
        residual = depth - predicted
        self._depth = predicted + self.gains.depth_filter_alpha * residual
        self._depth_rate += self.gains.depth_filter_beta * residual / dt
        self._depth_time = t

    def on_attitude(self, t: float, phi: float, theta: float, psi: float, q: float, r: float) -> None:
        """Roll, pitch, heading (rad, NED) and pitch and yaw rates (rad/s, FRD) from the IMU, taken at ``t`` (s)."""
        if not all(math.isfinite(v) for v in (t, phi, theta, psi, q, r)):
            return
        self._phi, self._theta, self._q, self._r = phi, theta, q, r
        unwrapped = psi if not self._headings else self._headings[-1][1] + wrap(psi - self._psi)
        self._psi = psi
        self._headings.append((t, unwrapped, r))
        while self._headings and self._headings[0][0] < t - MAX_BEAT_WINDOW:
            self._headings.popleft()

    def _beat_heading(self) -> tuple[float, float]:
        """Heading (rad) and yaw rate (rad/s) averaged over the last tail-beat period.

        The beat swings the heading by about +-2.6 deg and the yaw rate by +-16 deg/s at
        1 Hz (batch model): the loop must steer the mean, not chase the beat. The mean
        over one whole period rejects the beat and its harmonics.
        """
        frequency = self._command.frequency
        window = min(max(1.0 / frequency, MIN_BEAT_WINDOW), MAX_BEAT_WINDOW) if frequency > 0.0 else 0.0
        end = self._headings[-1][0]
        # The samples of the last period: (end - window, end], one period's worth at any sample rate.
        recent = [h for h in self._headings if h[0] > end - window + 1e-9]
        if len(recent) < 2:
            return self._psi, self._r
        return wrap(sum(h[1] for h in recent) / len(recent)), sum(h[2] for h in recent) / len(recent)

    def on_range(self, t: float, distance: float) -> None:
        """An echo sounder range (m) at ``t`` (s); inf or NaN (no echo) is skipped."""
        if not math.isfinite(distance) or not math.isfinite(self._depth):
            return
        seabed = self._depth + distance
        self._altitude = distance
        if self._range_time is None or not math.isfinite(self._seabed):
            self._seabed, self._seabed_rate, self._range_time = seabed, 0.0, t
            return
        dt = t - self._range_time
        if dt <= 0.0:
            return
        predicted = self._seabed + self._seabed_rate * dt
        residual = seabed - predicted
        self._seabed = predicted + self.gains.seabed_alpha * residual
        self._seabed_rate += self.gains.seabed_beta * residual / dt
        self._range_time = t

    @property
    def estimate(self) -> Estimate:
        """The current estimate."""
        return Estimate(self._north, self._east, self._depth, self._depth_rate, self._psi, self._speed,
                        self._seabed, self._altitude)

    def ready(self) -> bool:
        """Whether depth and attitude have been measured (the loops need both)."""
        return math.isfinite(self._depth) and math.isfinite(self._psi)

    # the loops
    def update(self, t: float) -> Command:
        """Advance the estimator and the loops to ``t`` (s); the command to send."""
        dt = 0.0 if self._time is None else max(t - self._time, 0.0)
        self._time = t
        self._dead_reckon(dt)
        if self._setpoint is None or not self.ready():
            self._command = replace(self._command, frequency=0.0, offset=0.0)
            return self._command
        setpoint = self._setpoint
        schedule = self._schedule()
        frequency = min(self._speed_map.frequency(setpoint.speed), self._limits.max_frequency)
        offset = self._heading_loop(self._heading_reference(setpoint), schedule, dt) if frequency > 0.0 else 0.0
        fin, weight = self._depth_loop(self._depth_reference(setpoint), schedule, dt)
        self._command = Command(frequency, offset, fin, weight)
        return self._command

    def _schedule(self) -> float:
        """Gain factor for the speed: control authority grows as its square."""
        speed = max(self._speed, 1e-3)
        return min(max((self.gains.nominal_speed / speed) ** 2, 0.25), 4.0)

    def _dead_reckon(self, dt: float) -> None:
        command = self._command
        steady = self._speed_map.speed(command.frequency) * self._speed_map.loss(
            command.offset, command.fin_angle, self.gains.fin_trim)
        self._speed += (steady - self._speed) * (1.0 - math.exp(-dt / self._speed_map.time_constant))
        if math.isfinite(self._psi) and self._headings:
            # The horizontal path: the surge's projection, and the sway of a turn (outward: opposite r).
            heading, rate = self._beat_heading()
            surge = self._speed * math.cos(self._theta)
            sway = -self._speed_map.sway_per_yaw_rate * rate
            self._north += (surge * math.cos(heading) - sway * math.sin(heading)) * dt
            self._east += (surge * math.sin(heading) + sway * math.cos(heading)) * dt

    def _heading_reference(self, setpoint: Setpoint) -> float:
        """The setpoint's heading, or line-of-sight along the active leg of the path."""
        if len(self._path) < 2:
            return setpoint.heading
        position = (self._north, self._east)
        while True:
            start, end = self._path[self._leg - 1], self._path[self._leg]
            along, cross = cross_track(start, end, position)
            length = math.dist(start, end)
            reached = math.dist(position, end) < self.gains.acceptance_radius or along >= length
            if not reached or self._leg == len(self._path) - 1:
                break
            self._leg += 1
        if reached:
            self._path_done = True
        course = math.atan2(end[1] - start[1], end[0] - start[0])
        return course - math.atan2(cross, self.gains.lookahead)

    def _heading_loop(self, reference: float, schedule: float, dt: float) -> float:
        g = self.gains
        heading, rate = self._beat_heading()
        error = wrap(reference - heading)
        # Positive offset turns to port (psi falls): the offset opposes the error.
        raw = -(g.heading_p * error + g.heading_i * self._heading_integral - g.heading_d * rate) * schedule
        offset = _clip(raw, self._limits.max_offset)
        self._heading_integral = _integrate(self._heading_integral, error, dt, -raw, self._limits.max_offset)
        return offset

    def _depth_reference(self, setpoint: Setpoint) -> tuple[float, float]:
        """Depth (m) and depth rate (m/s) to follow: the setpoint's, or the seabed's less the altitude."""
        if setpoint.mode is Mode.DEPTH:
            return setpoint.value, 0.0
        if not math.isfinite(self._seabed):
            return self._depth, 0.0  # no echo yet: hold the depth until the seabed is seen
        depth = self._seabed - setpoint.value
        if depth <= 0.0:
            return 0.0, 0.0
        return depth, self._seabed_rate

    def _depth_loop(self, reference: tuple[float, float], schedule: float, dt: float) -> tuple[float, float]:
        g = self.gains
        error = reference[0] - self._depth  # positive: go deeper, which fins leading edge down and weight forward do
        raw = (g.depth_p * error + g.depth_d * (reference[1] - self._depth_rate) + g.depth_i * self._depth_integral
               + g.pitch_d * self._q + g.pitch_p * max(abs(self._theta) - g.max_pitch, 0.0)
               * math.copysign(1.0, self._theta)) * schedule
        fin_range = min(g.fin_range, self._limits.max_fin - abs(g.fin_trim))
        demand = _clip(raw, fin_range)
        # Both actuators take the demand: the fins at once, the weight (which pitches the whole hull and
        # costs no drag) as fast as its stepper goes; both saturate together.
        self._depth_integral = _integrate(self._depth_integral, error, dt, raw, fin_range)
        # The weight follows the demand through a low-pass: the stepper should not chase sensor noise.
        blend = 1.0 - math.exp(-dt / g.weight_time_constant)
        self._weight += blend * (self._limits.travel * demand / fin_range - self._weight)
        return g.fin_trim + demand, self._weight
