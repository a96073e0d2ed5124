"""The survey plan's geometry and the figures that judge a flown survey."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_sim.frames import R_enu_flu, quaternion_from_matrix
from shark_sim.model.dynamics import R_zyx
from shark_sim.survey import SurveyPlan, assess, clearance, coverage, finished_at, on_lanes
from shark_sim.terrain import HeightMap, flat_seabed


def test_the_lawnmower_alternates_its_lanes_with_a_run_in_before_each() -> None:
    plan = SurveyPlan(lanes=3, leg_length=20.0, spacing=8.0, run_in=20.0)  # north first, lanes to starboard
    assert np.array(plan.waypoints()) == pytest.approx(np.array([(40.0, 0.0), (60.0, 8.0), (20.0, 8.0), (0.0, 16.0),
                                                                (40.0, 16.0)]))
    port = SurveyPlan(lanes=2, heading=math.pi / 2.0, side=-1)  # east first, the next lane to port (north)
    assert np.array(port.waypoints()) == pytest.approx(np.array([(0.0, 40.0), (8.0, 60.0), (8.0, 20.0)]))
    assert SurveyPlan.from_json(plan.to_json()) == plan
    with pytest.raises(ValueError, match=r'spacing: -1.0, must be positive'):
        SurveyPlan(spacing=-1.0)


def test_samples_belong_to_the_lane_they_fly_inside_the_area() -> None:
    plan = SurveyPlan()
    points = np.array([[25.0, 0.3], [25.0, 7.0], [30.0, 16.4], [10.0, 0.0], [45.0, 8.0], [30.0, 21.0]])
    lane, cross = on_lanes(plan, points)
    assert lane.tolist() == [0, 1, 2, -1, -1, -1]
    assert cross[:3] == pytest.approx([0.3, -1.0, 0.4])


def test_coverage_is_the_swath_over_the_spacing_on_a_straight_track() -> None:
    plan = SurveyPlan(lanes=3, spacing=8.0, swath_width=2.0)
    north = np.linspace(20.0, 40.0, 2001)
    track = np.vstack([np.column_stack([north, np.full_like(north, 8.0 * i)]) for i in range(3)])
    assert coverage(plan, track) == pytest.approx(2.0 / 8.0, abs=0.01)
    assert coverage(SurveyPlan(swath_width=8.0), track) == pytest.approx(1.0)
    # 3.5 m to port of the lines: the first lane's swath reaches half a metre beyond the area's edge.
    assert coverage(plan, track + np.array([0.0, -3.5])) == pytest.approx((1.5 + 2.0 + 2.0) / 24.0, abs=0.01)


def test_figures_of_a_track_off_its_lanes() -> None:
    plan = SurveyPlan()
    north = np.linspace(20.0, 40.0, 501)
    track = np.vstack([np.column_stack([north, np.full_like(north, 8.0 * i + 0.3)]) for i in range(3)])
    height = np.full(track.shape[0], plan.altitude + 0.2)
    figures = assess(plan, track, height, 123.0)
    assert figures.cross_track_rms == pytest.approx(0.3)
    assert figures.altitude_rms == pytest.approx(0.2)
    assert (figures.lanes_flown, figures.samples, figures.energy) == (3, 3 * 501, 123.0)


def test_clearance_is_the_echo_sounder_s_height_over_the_map_straight_below(rng: np.random.Generator) -> None:
    # A seabed sloping down to the north-east: depth 8 + 0.1 north + 0.05 east.
    north, east = np.meshgrid(np.arange(-50.0, 51.0), np.arange(-50.0, 51.0), indexing='ij')
    slope = HeightMap.centred(8.0 + 0.1 * north + 0.05 * east, 1.0)
    for _ in range(20):
        phi, theta, psi = rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi)
        cg = np.array([rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0), rng.uniform(1.0, 5.0)])
        sonar = cg + R_zyx(phi, theta, psi) @ np.array([0.3, 0.0, 0.12])
        enu = np.array([[cg[1], cg[0], -cg[2]]])
        q = quaternion_from_matrix(R_enu_flu(phi, theta, psi))[None, :]
        expected = 8.0 + 0.1 * sonar[0] + 0.05 * sonar[1] - sonar[2]
        assert clearance(slope, enu, q, 0.3, 0.12)[0] == pytest.approx(expected)
    assert clearance(flat_seabed(8.0), np.array([[0.0, 0.0, -5.0]]), np.array([[0.0, 0.0, 0.0, 1.0]]),
                     0.3, 0.12)[0] == pytest.approx(2.88)


def test_the_survey_ends_when_the_last_lane_is_left() -> None:
    plan = SurveyPlan(lanes=2)
    # Lane 0 north, out of the area (the turn), lane 1 south, then beyond its end.
    track = np.array([[25.0, 0.0], [39.0, 0.0], [45.0, 4.0], [35.0, 8.0], [21.0, 8.0], [19.0, 8.0], [10.0, 8.0]])
    assert finished_at(plan, track) == 5
    assert finished_at(plan, track[:5]) is None
    assert finished_at(plan, track[:2]) is None
