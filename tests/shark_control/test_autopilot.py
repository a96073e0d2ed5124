"""The autopilot's pure core: refusals, the speed map, frames, anti-windup, beat averaging, dead reckoning, guidance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_control.autopilot import (
    SPEED_TIME_CONSTANT,
    Autopilot,
    Gains,
    Limits,
    Mode,
    SensorGrid,
    Setpoint,
    SpeedMap,
    cross_track,
    default_speed_map,
    euler_from_quaternion,
    magnetic_heading,
    setpoint_error,
    wrap,
)
from shark_description.parameters import load_parameters
from shark_sim.frames import R_enu_flu, quaternion_from_matrix
from shark_sim.model.dynamics import R_zyx
from shark_sim.sensors import EARTH_FIELD_NED

SPEED_MAP = default_speed_map(load_parameters().pectoral_fins)
LIMITS = Limits(max_frequency=1.2, max_offset=math.radians(12.0), max_fin=math.radians(30.0), travel=0.04,
                max_speed=SPEED_MAP.speed(1.2), max_depth=20.0, min_altitude=0.5, max_altitude=30.0)


def pilot(**gains: float) -> Autopilot:
    return Autopilot(Gains(**gains), LIMITS, SPEED_MAP)


def feed(ap: Autopilot, t: float, depth: float, psi: float, theta: float = 0.0, r: float = 0.0) -> None:
    ap.on_depth(t, depth)
    ap.on_attitude(t, 0.0, theta, psi, 0.0, r)


@pytest.mark.parametrize(('setpoint', 'reason'), [
    (Setpoint(Mode.DEPTH, 25.0, 0.0, 0.5), 'value 25 m (depth) outside [0, 20] m'),
    (Setpoint(Mode.DEPTH, -1.0, 0.0, 0.5), 'value -1 m (depth) outside [0, 20] m'),
    (Setpoint(Mode.ALTITUDE, 0.2, 0.0, 0.5), "value 0.2 m (altitude) outside [0.5, 30] m (the echo sounder's range)"),
    (Setpoint(Mode.DEPTH, 2.0, 0.0, 1.5), 'speed 1.5 m/s outside [0, 1.212] m/s (the gait at its top frequency)'),
    (Setpoint(Mode.DEPTH, 2.0, math.nan, 0.5), 'heading is nan'),
    (Setpoint(Mode.ALTITUDE, math.inf, 0.0, 0.5), 'value is inf'),
])
def test_bad_setpoints_are_refused_naming_the_field_and_the_limit(setpoint: Setpoint, reason: str) -> None:
    assert setpoint_error(setpoint, LIMITS) == reason
    ap = pilot()
    good = Setpoint(Mode.DEPTH, 3.0, 0.0, 0.5)
    assert ap.set_setpoint(good) is None
    assert ap.set_setpoint(setpoint) == reason
    assert ap.setpoint == good, 'the last valid setpoint stays'


def test_the_speed_map_inverts_and_refuses_a_bad_table() -> None:
    for f in (0.1, 0.5, 0.9, 1.2):
        assert SPEED_MAP.frequency(SPEED_MAP.speed(f)) == pytest.approx(f)
    assert SPEED_MAP.speed(0.0) == 0.0
    with pytest.raises(ValueError, match=r'speeds \[0.5, 0.4\] must be finite, positive and increasing'):
        SpeedMap((0.5, 1.0), (0.5, 0.4), 4.0, 4.5)
    with pytest.raises(ValueError, match='2 frequencies and 1 speeds'):
        SpeedMap((0.5, 1.0), (0.5,), 4.0, 4.5)


def test_euler_angles_invert_the_rep103_quaternion(rng: np.random.Generator) -> None:
    for _ in range(50):
        phi, theta, psi = rng.uniform(-0.6, 0.6), rng.uniform(-1.2, 1.2), rng.uniform(-math.pi, math.pi)
        q = quaternion_from_matrix(R_enu_flu(phi, theta, psi))
        assert euler_from_quaternion(*q) == pytest.approx((phi, theta, psi), abs=1e-9)


def test_the_tilt_compensated_magnetometer_gives_the_heading(rng: np.random.Generator) -> None:
    for _ in range(50):
        phi, theta, psi = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi)
        body = R_zyx(phi, theta, psi).T @ EARTH_FIELD_NED
        assert wrap(magnetic_heading(tuple(body), phi, theta) - psi) == pytest.approx(0.0, abs=1e-9)


def test_heading_integral_does_not_wind_up_while_the_offset_saturates() -> None:
    ap = pilot(heading_i=0.5)
    ap.set_setpoint(Setpoint(Mode.DEPTH, 5.0, math.radians(90.0), 1.0))
    t = 0.0
    for _ in range(2000):  # 100 s at 20 Hz, 90 deg off: the offset sits at its limit all along
        feed(ap, t, 5.0, 0.0)
        command = ap.update(t)
        t += 0.05
    assert command.offset == pytest.approx(-LIMITS.max_offset)
    # Now 10 deg past the target the other way: with a wound-up integral (0.5 x 100 s x 1.57 rad) the
    # offset would stay saturated for minutes; without, it reverses once the beat-averaged heading
    # (a second's window at 1 Hz) has seen the change.
    for _ in range(30):
        feed(ap, t, 5.0, math.radians(100.0))
        command = ap.update(t)
        t += 0.05
    assert command.offset > 0.0


def test_depth_integral_does_not_wind_up_while_the_fins_saturate() -> None:
    ap = pilot()
    ap.set_setpoint(Setpoint(Mode.DEPTH, 15.0, 0.0, 1.0))
    t = 0.0
    for _ in range(2000):  # 10 m too shallow for 100 s: full dive
        feed(ap, t, 5.0, 0.0)
        command = ap.update(t)
        t += 0.05
    assert command.fin_angle == pytest.approx(Gains().fin_trim + Gains().fin_range)
    for _ in range(30):  # half a metre too deep (the depth filter takes a moment to see it)
        feed(ap, t, 15.5, 0.0)
        command = ap.update(t)
        t += 0.05
    assert command.fin_angle < Gains().fin_trim


def test_the_heading_loop_steers_the_beat_mean_not_the_beat() -> None:
    ap = pilot()
    ap.set_setpoint(Setpoint(Mode.DEPTH, 5.0, 0.0, 1.0))
    t, offsets = 0.0, []
    for k in range(3000):  # the IMU at 100 Hz, the loop at 20 Hz; the beat swings the heading +-2.6 deg at 1 Hz
        beat = 2.0 * math.pi * 1.0 * t
        feed(ap, t, 5.0, math.radians(2.6) * math.sin(beat), r=math.radians(2.6) * 2.0 * math.pi * math.cos(beat))
        if k % 5 == 0:
            offsets.append(ap.update(t).offset)
        t += 0.01
    # Chasing the beat would swing the offset by 2 x (2.6 deg x 2.0 + 16 deg/s x 3.0 s): all of its range.
    assert max(abs(o) for o in offsets[100:]) < math.radians(1.0)


def test_dead_reckoning_follows_the_speed_map_along_the_heading() -> None:
    ap = pilot()
    psi = math.radians(30.0)
    speed = 0.8
    ap.set_setpoint(Setpoint(Mode.DEPTH, 5.0, psi, speed))
    t = 0.0
    for k in range(20000):  # 200 s
        feed(ap, t, 5.0, psi)
        if k % 5 == 0:
            ap.update(t)
        t += 0.01
    estimate = ap.estimate
    # From rest through the surge lag: speed x (t - tau) once the lag has died out.
    travelled = speed * (t - SPEED_TIME_CONSTANT)
    assert math.hypot(estimate.north, estimate.east) == pytest.approx(travelled, rel=0.01)
    assert math.atan2(estimate.east, estimate.north) == pytest.approx(psi, abs=1e-6)


def test_cross_track_is_positive_to_starboard() -> None:
    along, cross = cross_track((0.0, 0.0), (10.0, 0.0), (4.0, 1.5))  # heading north, 1.5 m east
    assert (along, cross) == pytest.approx((4.0, 1.5))
    assert cross_track((0.0, 0.0), (0.0, 10.0), (3.0, 2.0))[1] == pytest.approx(-3.0)  # heading east, 3 m north


def test_line_of_sight_steers_back_to_the_line_and_switches_legs() -> None:
    ap = pilot()
    ap.set_setpoint(Setpoint(Mode.DEPTH, 5.0, math.radians(120.0), 1.0))  # the path overrides the heading
    ap.set_origin(0.0, 3.0)
    ap.set_path([(50.0, 3.0), (50.0, 30.0)])  # north along east = 3, then east
    feed(ap, 0.0, 5.0, 0.0)
    ap.update(0.0)
    assert (ap.leg.index, ap.leg.cross_track, ap.leg.done) == (0, 0.0, False)
    ap.set_origin(10.0, 5.0)  # the estimate 2 m to starboard of the line, heading along it
    feed(ap, 0.05, 5.0, 0.0)
    command = ap.update(0.05)
    assert ap.leg.cross_track == pytest.approx(2.0, abs=0.01)
    assert command.offset > 0.0, 'starboard of the line: turn to port'
    ap.set_origin(50.1, 3.0)  # past the first waypoint: the next leg, heading east
    feed(ap, 0.1, 5.0, 0.0)
    command = ap.update(0.1)
    assert ap.leg.index == 1
    assert command.offset < 0.0, 'the next leg lies to starboard'
    ap.set_origin(50.0, 30.5)
    feed(ap, 0.15, 5.0, math.radians(90.0))
    ap.update(0.15)
    assert ap.leg.done


def test_altitude_mode_follows_the_seabed_and_skips_pings_without_echo() -> None:
    ap = pilot()
    ap.set_setpoint(Setpoint(Mode.ALTITUDE, 2.0, 0.0, 1.0))
    feed(ap, 0.0, 5.0, 0.0)
    first = ap.update(0.0)
    assert first.fin_angle == pytest.approx(Gains().fin_trim), 'no echo yet: hold the depth'
    t = 0.0
    for _ in range(20):
        ap.on_range(t, 4.0)  # seabed at 9 m: 2 m too high
        ap.on_range(t + 0.05, math.inf)  # a dropout
        ap.on_range(t + 0.06, math.nan)
        feed(ap, t, 5.0, 0.0)
        t += 0.1
    assert ap.estimate.seabed == pytest.approx(9.0)
    assert ap.estimate.altitude == 4.0
    assert ap.update(t).fin_angle > Gains().fin_trim, 'too high: dive'


def test_the_sensor_grid_names_the_last_sample_sent() -> None:
    depth = SensorGrid.of(20.0, 0.04)  # stamped every 50 ms, sent 40 ms later
    assert depth.last_sent(39_999_999) is None
    assert depth.last_sent(40_000_000) == 0
    assert depth.last_sent(89_999_999) == 0
    assert depth.last_sent(90_000_000) == 50_000_000
