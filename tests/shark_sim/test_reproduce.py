"""shark-reproduce end to end: the paper's experiments as one batch, and what they must show."""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shark_description.parameters import FormulationName, SharkParameters
from shark_sim import metrics
from shark_sim.batch import Case, simulate
from shark_sim.calibrate import cruise_speeds
from shark_sim.figures import FIGURES
from shark_sim.model.vehicle import DofSet
from shark_sim.reproduce import (
    COMPARISON_FIGURE,
    EXPERIMENT_TAIL,
    DrawingWorkers,
    ExperimentError,
    build_cases,
    default_experiment_file,
    load_experiments,
)

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def by_frequency(rows: list[dict[str, Any]], along: str) -> dict[float, list[dict[str, Any]]]:
    """Rows grouped by frequency, each group sorted by ``along``."""
    return {f: sorted((r for r in rows if r['frequency_hz'] == f), key=lambda r: r[along])
            for f in sorted({r['frequency_hz'] for r in rows})}


FORMULATIONS = ('paper', 'emulator')


@pytest.fixture(scope='module')
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any], str]:
    out = tmp_path_factory.mktemp('reproduction')
    done = subprocess.run([sys.executable, '-m', 'shark_sim.reproduce', '--out', str(out)],
                          capture_output=True, text=True, timeout=600, check=True)
    with (out / 'metrics.json').open(encoding='utf-8') as stream:
        return out, json.load(stream), done.stdout


@pytest.mark.slow
def test_writes_every_artefact_and_says_where(reproduction: tuple[Path, dict[str, Any], str]) -> None:
    out, result, stdout = reproduction
    assert f'{out}/metrics.json' in stdout
    assert set(result) == {*FORMULATIONS, 'run'}
    for formulation in FORMULATIONS:
        six_dof = bool(result[formulation]['six_dof'])
        for name in FIGURES if six_dof else FIGURES[:-1]:
            data = (out / formulation / name).read_bytes()
            assert data.startswith(PNG_MAGIC), name
            assert len(data) > 10_000, f'{name} looks empty'
    assert (out / COMPARISON_FIGURE).read_bytes().startswith(PNG_MAGIC)
    table = (out / 'comparison.md').read_text(encoding='utf-8')
    assert '| quantity | paper | `paper` formulation | `emulator` formulation | why they differ |' in table
    assert '| cruise speed at 1.2 Hz, offset 0 | 1.05 m/s |' in table
    assert 'Why the turning results differ' in table
    assert 'The level-cruise point' in table


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_calibrated_cruise_speed(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    top = max(result[formulation]['surge'], key=lambda r: r['frequency_hz'])
    assert top['frequency_hz'] == 1.2
    assert top['steady_speed_m_s'] == pytest.approx(1.05, rel=0.03)
    assert top['settled']


@pytest.mark.slow
def test_time_to_cruise(reproduction: tuple[Path, dict[str, Any], str]) -> None:
    _, result, _ = reproduction
    top = max(result['emulator']['surge'], key=lambda r: r['frequency_hz'])
    assert 5.0 <= top['time_to_95_s'] <= 12.0


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_speed_linear_in_frequency(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    rows = [r for r in result[formulation]['speed'] if r['offset_deg'] == 0.0]
    assert min(r['frequency_hz'] for r in rows) == 0.2
    assert max(r['frequency_hz'] for r in rows) == 1.2
    assert all(r['settled'] for r in rows)
    lin0 = next(r for r in result[formulation]['speed_linearity'] if r['offset_deg'] == 0.0)
    assert lin0['r2'] >= 0.99


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_offset_lowers_speed(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    for f, rows in by_frequency(result[formulation]['speed'], 'offset_deg').items():
        speeds = [r['mean_speed_m_s'] for r in rows]
        assert speeds == sorted(speeds, reverse=True), f


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_turning_radius_falls_with_offset(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    for f, rows in by_frequency(result[formulation]['turning'], 'offset_deg').items():
        radii = [r['radius_m'] for r in rows]
        assert all(b < a for a, b in itertools.pairwise(radii)), (f, radii)
        # The circle fit and the ratio of mean speed to mean yaw rate describe the same turn; the paper's long
        # tail yaws so much within a beat that its fit needs a quarter circle of the 30 s after fit_from_s.
        for row in rows:
            arc = row['speed_m_s'] * 30.0
            if formulation == 'emulator' or arc > 0.5 * math.pi * row['radius_m']:
                assert row['radius_m'] == pytest.approx(row['radius_from_rates_m'], rel=0.05)
            assert row['yaw_rate_deg_s'] < 0.0, 'positive offset turns to port'


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_fins_dive(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    for rows in by_frequency(result[formulation]['diving'], 'fin_angle_deg').values():
        velocity = [r['diving_velocity_m_s'] for r in rows]
        assert velocity == sorted(velocity), 'more fin, faster dive'
        assert velocity[0] < 0.0, 'fins at 0 deg rise slowly (C_L(0) < 0)'
        assert velocity[-1] > 0.0


@pytest.mark.slow
def test_paper_fins_dive_faster_than_the_emulators(reproduction: tuple[Path, dict[str, Any], str]) -> None:
    # The geometric fin angle keeps its lift however fast the shark sinks; the local angle of attack loses atan(w/u).
    _, result, _ = reproduction
    for paper, emulator in zip(result['paper']['diving'], result['emulator']['diving'], strict=True):
        assert (paper['frequency_hz'], paper['fin_angle_deg']) == (emulator['frequency_hz'], emulator['fin_angle_deg'])
        if paper['fin_angle_deg'] >= 20.0:
            assert paper['diving_velocity_m_s'] > emulator['diving_velocity_m_s'], paper


@pytest.mark.slow
@pytest.mark.parametrize('formulation', FORMULATIONS)
def test_spiral_descends_while_turning(reproduction: tuple[Path, dict[str, Any], str], formulation: str) -> None:
    _, result, _ = reproduction
    spiral = result[formulation]['spiral']
    assert spiral['descent_rate_m_s'] > 0.0
    assert spiral['yaw_rate_deg_s'] < 0.0
    assert math.isfinite(spiral['radius_m'])


@pytest.mark.slow
def test_attitude_bounded_in_six_dof(reproduction: tuple[Path, dict[str, Any], str]) -> None:
    _, result, _ = reproduction
    emulator = result['emulator']
    rows = emulator['six_dof']
    cases = (len(emulator['surge']) + len(emulator['speed']) + len(emulator['turning']) + len(emulator['diving'])
             + 1 + 1)  # the spiral and the level cruise
    assert len(rows) == cases
    for row in rows:
        assert row['finite'], row['case']
        assert row['max_abs_pitch_deg'] < 30.0, row
        assert row['max_abs_roll_deg'] < 5.0, row
    # Diving with the fins pitches nose down in 6-DOF: no control reversal.
    dive = next(r for r in rows if r['case'].startswith('diving/') and r['case'].endswith('_a30'))
    assert dive['final_pitch_deg'] < 0.0
    assert result['paper']['six_dof'] == [], 'the paper froze roll and pitch; its formulation runs so only'


@pytest.mark.slow
def test_level_cruise_trimmed_is_faster_than_the_calibration(reproduction: tuple[Path, dict[str, Any], str]) -> None:
    # The drag fit is lower at the zero-lift 5.6 deg than at 0 deg: the trimmed cruise is faster, and level.
    _, result, _ = reproduction
    for formulation in FORMULATIONS:
        calibrated = max(result[formulation]['surge'], key=lambda r: r['frequency_hz'])['steady_speed_m_s']
        for row in result[formulation]['level_cruise']:
            assert row['fin_angle_deg'] == pytest.approx(5.61, abs=0.01)
            assert row['speed_m_s'] > 1.05 * calibrated, (formulation, row)
            assert abs(row['depth_rate_m_s']) < 0.05, (formulation, row)


@pytest.mark.slow
def test_calibration_reproduces_the_yaml_value(params: SharkParameters) -> None:
    exp = load_experiments(default_experiment_file(), params)
    settings = (params.gait.max_frequency, exp.duration, exp.dt, exp.sample_period, exp.average_periods)
    length = params.tail.link_length
    speeds = cruise_speeds(params, [length * 0.97, length, length * 1.03], *settings)
    assert speeds[1] == pytest.approx(1.05, abs=0.002), 'the YAML value is the calibrated one'
    assert np.all(np.diff(speeds) > 0.0)
    # The paper's model never reaches 1.05 m/s; its YAML value is the fastest, within 3 % of it.
    length = params.formulations.paper_link_length
    speeds = cruise_speeds(params, [length * 0.97, length, length * 1.03], *settings,
                           formulation=FormulationName.PAPER)
    assert speeds[1] == pytest.approx(1.05, rel=0.03)
    assert speeds[1] > max(speeds[0], speeds[2])


def test_the_experiments_step_is_converged(params: SharkParameters) -> None:
    # The reproduction's step (5 ms) against 1 ms, on what it measures: period means over the last periods.
    exp = load_experiments(default_experiment_file(), params)
    assert {case.actuation for case in build_cases(exp)} == {EXPERIMENT_TAIL}
    def figures(dt: float) -> np.ndarray:
        cases = [Case('cruise', 1.2, dofs=DofSet.HORIZONTAL, actuation=EXPERIMENT_TAIL),
                 Case('turn, 6-DOF', 1.2, math.radians(12), actuation=EXPERIMENT_TAIL)]
        traj = simulate(params, cases, 20.0, dt, exp.sample_period)
        return np.array([metrics.period_mean(traj.t, traj.x[case, :, column], 1.2, exp.average_periods)
                         for case, column in ((0, 6), (1, 11), (1, 3), (1, 4))])
    assert exp.dt >= 4e-3, 'the step this test is for'
    coarse, fine = figures(exp.dt), figures(1e-3)
    # Surge speed and yaw rate to 1e-6; roll and pitch, means of a few thousandths of a radian, to 1e-3.
    np.testing.assert_allclose(coarse[:2], fine[:2], rtol=1e-6)
    np.testing.assert_allclose(coarse[2:], fine[2:], rtol=1e-3)


def test_experiment_file_errors_name_the_key(params: SharkParameters, tmp_path: Path) -> None:
    bad = tmp_path / 'experiments.yaml'
    text = default_experiment_file().read_text(encoding='utf-8').replace('frequency_hz: 0.5', 'frequency_hz: 1.5')
    bad.write_text(text, encoding='utf-8')
    with pytest.raises(ExperimentError, match=r'^spiral\.frequency_hz: expected a number in \[0\.001, 1\.2\]'):
        load_experiments(bad, params)


def test_command_line_reports_bad_input(tmp_path: Path) -> None:
    missing = tmp_path / 'nope.yaml'
    done = subprocess.run([sys.executable, '-m', 'shark_sim.reproduce', '--experiments', str(missing),
                           '--out', str(tmp_path)], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2
    assert 'shark-reproduce:' in done.stderr
    assert 'nope.yaml' in done.stderr


def test_drawing_workers_draw_what_they_are_sent(tmp_path: Path) -> None:
    # os.mkdir stands in for a drawing: it lands a directory, or fails when its parent is missing.
    with DrawingWorkers('os') as workers:
        workers.draw([('mkdir', (str(tmp_path / name),)) for name in 'abc'])
    assert sorted(p.name for p in tmp_path.iterdir()) == ['a', 'b', 'c']  # both workers' share


@pytest.mark.parametrize('failing', [0, 1], ids=['the first worker', 'the worker it forked'])
def test_a_failed_drawing_fails_the_run_and_the_others_still_land(tmp_path: Path, failing: int) -> None:
    drawings = [('mkdir', (str(tmp_path / 'd'),))]
    drawings.insert(failing, ('mkdir', (str(tmp_path / 'missing' / 'x'),)))  # the k-th drawing: worker k's
    with DrawingWorkers('os') as workers, pytest.raises(RuntimeError, match='exit code 1'):
        workers.draw(drawings)
    assert (tmp_path / 'd').exists()


def test_drawing_workers_given_nothing_stop_when_left() -> None:
    with DrawingWorkers('os') as workers:
        process = workers._process
        assert process is not None
        assert process.is_alive()
    assert process.exitcode == 0
