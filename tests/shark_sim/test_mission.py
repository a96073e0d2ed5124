"""The mission's summary reports only what ran, with the batch model's figure beside each."""

from __future__ import annotations

import math

import pytest

from shark_description.parameters import SharkParameters
from shark_sim.mission import DEFAULT_MISSION, Figures, Phase, model_figures, summary


def test_a_phase_that_never_started_is_reported_as_not_run() -> None:
    ran = Phase('cruise', 25.0, 1.2, started=True, speeds=[1.0, 1.2], yaw_rates=[0.0, math.radians(2.0)],
                depths=[5.0, 5.5])
    never = Phase('turn', 20.0, 1.2, offset_deg=10.0)
    lines = summary([ran, never])
    assert 'speed  1.10 m/s' in lines[1]
    assert 'yaw rate  +1.00 deg/s' in lines[1]
    assert 'depth change  +0.50 m' in lines[1]
    assert 'turn' in lines[2]
    assert 'not run' in lines[2]
    assert 'speed' not in lines[2], 'no figure for a phase whose commands nobody received'


def test_the_summary_sets_the_models_figure_beside_each_measured_one() -> None:
    ran = Phase('cruise', 25.0, 1.2, started=True, speeds=[1.0, 1.2], yaw_rates=[0.0, 0.0], depths=[5.0, 5.5])
    lines = summary([ran], [Figures(1.19, -0.01, -1.12)])
    assert 'batch model' in lines[0]
    assert 'speed  1.10 m/s ( 1.19)' in lines[1]
    assert 'yaw rate  +0.00 deg/s ( -0.01)' in lines[1]
    assert 'depth change  +0.50 m ( -1.12)' in lines[1]


@pytest.mark.slow
def test_the_models_mission_turns_dives_and_surfaces(params: SharkParameters) -> None:
    # A shortened default mission through the batch model on the graph's actuation.
    phases = [Phase(p.name, 0.5 * p.duration, p.frequency, p.offset_deg, p.fin_deg, p.weight)
              for p in DEFAULT_MISSION]
    cruise, turn, dive, rise = model_figures(phases, 1.0, params)
    assert cruise.speed > 0.8
    assert abs(cruise.yaw_rate) < 0.5
    assert abs(cruise.depth_change) < 1.0, 'trimmed at the zero-lift fin angle: about level'
    assert turn.yaw_rate > 5.0, 'a positive offset turns to port: positive yaw rate in REP-103'
    assert dive.depth_change > 1.0
    assert rise.depth_change < -1.0
