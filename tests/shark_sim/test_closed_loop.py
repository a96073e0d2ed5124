"""The autopilot flying the model in-process (where its gains were tuned), and the speed map it relies on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_control.autopilot import SPEED_MAP_FREQUENCIES, SPEED_MAP_SPEEDS, Mode, Setpoint, default_speed_map, wrap
from shark_description.parameters import SharkParameters, load_parameters
from shark_sim.batch import Actuation, Case, simulate
from shark_sim.closed_loop import default_autopilot, fly, rms
from shark_sim.survey import SurveyPlan, assess
from shark_sim.terrain import flat_seabed

pytestmark = pytest.mark.slow

SPEED_MAP = default_speed_map(load_parameters().pectoral_fins)


def test_the_speed_map_is_the_batch_model_s(params: SharkParameters) -> None:
    cases = [Case(f'{f}', f, fin_angle=math.radians(5.6), actuation=Actuation.SERVO) for f in SPEED_MAP_FREQUENCIES]
    runs = simulate(params, cases, 80.0)
    steady = runs.t > 50.0
    speeds = np.hypot(runs.x[:, steady, 6], runs.x[:, steady, 7]).mean(axis=1)
    assert speeds == pytest.approx(SPEED_MAP_SPEEDS, rel=2e-3)


def test_depth_hold_from_the_sensors(params: SharkParameters) -> None:
    ap = default_autopilot(params, SPEED_MAP)
    flight = fly(params, ap, [(0.0, Setpoint(Mode.DEPTH, 6.0, 0.0, 0.5))], 60.0, initial_depth=5.0, seed=7)
    held = flight.t > 30.0
    assert rms(flight.x[held, 2] - 6.0) <= 0.1
    assert abs(flight.commands[held, 3]).max() < params.barycenter.travel, 'the weight is not at its end stop'


def test_a_90_deg_heading_step_settles_within_3_deg_in_25_s(params: SharkParameters) -> None:
    ap = default_autopilot(params, SPEED_MAP)
    step = math.radians(90.0)
    flight = fly(params, ap, [(0.0, Setpoint(Mode.DEPTH, 5.0, 0.0, 1.0)), (20.0, Setpoint(Mode.DEPTH, 5.0, step, 1.0))],
                 60.0, initial_depth=5.0, seed=7)
    after = flight.t >= 20.0
    error = np.degrees([wrap(step - psi) for psi in flight.x[after, 5]])
    beat = 100  # samples of 10 ms in one period at 1.0 Hz
    mean = np.convolve(error, np.ones(beat) / beat, mode='valid')
    outside = np.nonzero(np.abs(mean) > 3.0)[0]
    assert abs(mean[0]) > 80.0
    assert (outside[-1] + beat) * 0.01 <= 25.0


def test_altitude_hold_over_flat_ground_at_half_a_metre_per_second_within_15_cm(params: SharkParameters) -> None:
    """The issue's 0.15 m RMS over flat ground; over the reef the climb rate bounds it (test_autopilot_graph)."""
    ap = default_autopilot(params, SPEED_MAP)
    flight = fly(params, ap, [(0.0, Setpoint(Mode.ALTITUDE, 2.0, 0.0, 0.5))], 65.0, initial_depth=5.0, seed=7,
                 seabed=flat_seabed(8.0))
    held = flight.t > 25.0
    sonar = params.altimeter
    x = flight.x[held]
    # Depth of the echo sounder: the CG's, plus its body offset turned by pitch and roll.
    probe_depth = x[:, 2] - np.sin(x[:, 4]) * sonar.x + np.cos(x[:, 4]) * np.cos(x[:, 3]) * sonar.z
    assert np.hypot(x[:, 6], x[:, 7]).mean() == pytest.approx(0.5, abs=0.05)
    assert rms(8.0 - probe_depth - 2.0) <= 0.15


def test_survey_over_flat_ground_keeps_to_its_lanes(params: SharkParameters) -> None:
    plan = SurveyPlan()
    ap = default_autopilot(params, SPEED_MAP)
    seabed = flat_seabed(8.0)
    flight = fly(params, ap, [(0.0, Setpoint(Mode.ALTITUDE, plan.altitude, 0.0, plan.speed))], 240.0,
                 initial_depth=5.9, seed=7, seabed=seabed, path=plan.waypoints())
    figures = assess(plan, flight.x[:, :2], None, math.nan)
    assert figures.lanes_flown == plan.lanes
    assert figures.cross_track_rms <= 0.5
