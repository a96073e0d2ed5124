"""shark-reproduce: the paper's five experiment groups as one batch, in both formulations.

Runs every case of ``config/experiments.yaml`` with the paper's restrictions
(surge-sway-yaw for the horizontal groups, roll and pitch frozen for the vertical
ones) in each formulation of the parameter set (``paper``: the published
equations, errata fixed; ``emulator``: the simulator's physics), and every case of
a formulation meant for 6-DOF again in full 6-DOF to check the attitude stays
bounded. Writes ``metrics.json`` (keyed by formulation), figures mirroring the
paper's Figs. 8-14 per formulation (``paper/``, ``emulator/``), one figure of the
two side by side, and the three-way ``comparison.md`` into the output folder.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import multiprocessing
import os
import sys
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from shark_description.errors import ParameterError
from shark_description.parameters import (
    FormulationName,
    SharkParameters,
    add_robot_parameters_argument,
    load_parameter_files,
)
from shark_description.share import share_directory
from shark_sim import metrics
from shark_sim.batch import Actuation, Case, Trajectories, simulate
from shark_sim.model.vehicle import DofSet
from shark_sim.progress import ProgressBar

# Published figures the reproduction is compared with (model notes section 8).
PAPER_CRUISE_SPEED = 1.05  # m/s at 1.2 Hz, offset 0 (paper Fig. 8)
PAPER_CRUISE_TIME = 10.0  # s to reach it, "about 10 s" (paper Fig. 8)
PAPER_MIN_RADIUS_BL = 1.4  # body lengths at 0.2 Hz, 12 deg offset (paper Fig. 10)
SIX_DOF = 'six_dof'
LEVEL = 'level_cruise'
FORMULATIONS = (FormulationName.PAPER, FormulationName.EMULATOR)
# How every run at the experiments' step drives the tail (the reproduction, the calibration, the turning
# study): the paper's kinematic tail at the RK4 stages' times, which that step's convergence rests on.
EXPERIMENT_TAIL = Actuation.KINEMATIC_STAGES


class ExperimentError(ValueError):
    """The experiment file is malformed; the message names the key."""


@dataclass(frozen=True)
class Experiments:
    """The experiment definition, SI (rad, Hz, s)."""

    dt: float
    sample_period: float
    duration: float
    average_periods: int
    surge_frequencies: tuple[float, ...]
    speed_frequencies: tuple[float, ...]
    speed_offsets: tuple[float, ...]
    turning_frequencies: tuple[float, ...]
    turning_offsets: tuple[float, ...]
    turning_fit_from: float
    diving_frequencies: tuple[float, ...]
    diving_fin_angles: tuple[float, ...]
    spiral_frequency: float
    spiral_offset: float
    spiral_fin_angle: float


def _number(data: dict[str, Any], group: str, key: str, low: float, high: float) -> float:
    try:
        value = data[group][key]
    except (KeyError, TypeError):
        raise ExperimentError(f'{group}.{key}: missing') from None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise ExperimentError(f'{group}.{key}: expected a number in [{low}, {high}], got {value!r}')
    return float(value)


def _numbers(data: dict[str, Any], group: str, key: str, low: float, high: float) -> tuple[float, ...]:
    try:
        values = data[group][key]
    except (KeyError, TypeError):
        raise ExperimentError(f'{group}.{key}: missing') from None
    if not isinstance(values, list) or not values:
        raise ExperimentError(f'{group}.{key}: expected a non-empty list, got {values!r}')
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
            raise ExperimentError(f'{group}.{key}: expected numbers in [{low}, {high}], got {value!r}')
    return tuple(float(v) for v in values)


def load_experiments(path: Path, params: SharkParameters) -> Experiments:
    """Read and check the experiment file against the robot's limits."""
    with path.open(encoding='utf-8') as stream:
        data = yaml.safe_load(stream)
    if not isinstance(data, dict):
        raise ExperimentError(f'{path}: expected a mapping')
    f_max = params.gait.max_frequency
    # Rounded so a limit of 30 deg read back from radians still admits 30.
    off_max = round(math.degrees(params.gait.max_offset), 9)
    fin_max = round(math.degrees(params.fin_servo.angle_limit), 9)
    rad = math.radians
    return Experiments(
        dt=_number(data, 'integration', 'dt_s', 1e-5, 0.01),
        sample_period=_number(data, 'integration', 'sample_period_s', 1e-4, 1.0),
        duration=_number(data, 'integration', 'duration_s', 1.0, 3600.0),
        average_periods=int(_number(data, 'integration', 'average_periods', 1, 100)),
        surge_frequencies=_numbers(data, 'surge', 'frequencies_hz', 1e-3, f_max),
        speed_frequencies=_numbers(data, 'speed', 'frequencies_hz', 1e-3, f_max),
        speed_offsets=tuple(rad(v) for v in _numbers(data, 'speed', 'offsets_deg', 0.0, off_max)),
        turning_frequencies=_numbers(data, 'turning', 'frequencies_hz', 1e-3, f_max),
        turning_offsets=tuple(rad(v) for v in _numbers(data, 'turning', 'offsets_deg', -off_max, off_max)),
        turning_fit_from=_number(data, 'turning', 'fit_from_s', 0.0, 3600.0),
        diving_frequencies=_numbers(data, 'diving', 'frequencies_hz', 1e-3, f_max),
        diving_fin_angles=tuple(rad(v) for v in _numbers(data, 'diving', 'fin_angles_deg', -fin_max, fin_max)),
        spiral_frequency=_number(data, 'spiral', 'frequency_hz', 1e-3, f_max),
        spiral_offset=rad(_number(data, 'spiral', 'offset_deg', -off_max, off_max)),
        spiral_fin_angle=rad(_number(data, 'spiral', 'fin_angle_deg', -fin_max, fin_max)),
    )


def _label(group: str, f: float, offset: float = 0.0, fin: float = 0.0) -> str:
    return f'{group}/f{f:g}_o{math.degrees(offset):g}_a{math.degrees(fin):g}'


def zero_lift_fin_angle(params: SharkParameters) -> float:
    """Fin angle (rad) of zero lift, -C_L(0) / C_L': the trim of a level cruise (5.6 deg)."""
    fin = params.pectoral_fins
    return -fin.lift_at_zero / fin.lift_slope


def build_cases(exp: Experiments, formulation: FormulationName = FormulationName.EMULATOR,
                six_dof: bool = True, trim: float | None = None) -> list[Case]:
    """Every case with the paper's restrictions, then (``six_dof``) each again in 6-DOF.

    ``trim`` (rad) adds the level cruise at the top frequency with the fins at that
    angle, roll and pitch frozen (and in 6-DOF with the rest). The tail is driven as
    :data:`EXPERIMENT_TAIL`.
    """
    horizontal = DofSet.HORIZONTAL
    vertical = DofSet.FROZEN_ROLL_PITCH
    cases = [Case(_label('surge', f), f, dofs=horizontal) for f in exp.surge_frequencies]
    cases += [Case(_label('speed', f, o), f, o, dofs=horizontal)
              for o in exp.speed_offsets for f in exp.speed_frequencies]
    cases += [Case(_label('turning', f, o), f, o, dofs=horizontal)
              for f in exp.turning_frequencies for o in exp.turning_offsets]
    cases += [Case(_label('diving', f, 0.0, a), f, 0.0, a, dofs=vertical)
              for f in exp.diving_frequencies for a in exp.diving_fin_angles]
    cases.append(Case(_label('spiral', exp.spiral_frequency, exp.spiral_offset, exp.spiral_fin_angle),
                      exp.spiral_frequency, exp.spiral_offset, exp.spiral_fin_angle, dofs=vertical))
    if trim is not None:
        top = max(exp.surge_frequencies)
        cases.append(Case(_label(LEVEL, top, 0.0, trim), top, 0.0, trim, dofs=vertical))
    cases = [replace(c, formulation=formulation, actuation=EXPERIMENT_TAIL) for c in cases]
    full = [replace(c, name=f'{SIX_DOF}/{c.name}', dofs=DofSet.FULL) for c in cases] if six_dof else []
    return cases + full


def _subset(traj: Trajectories, first: int, count: int) -> Trajectories:
    return Trajectories(t=traj.t, x=traj.x[first:first + count], cases=traj.cases[first:first + count])


def _group(traj: Trajectories, group: str) -> list[tuple[Case, np.ndarray]]:
    return [(case, traj.x[i]) for i, case in enumerate(traj.cases) if case.name.startswith(group + '/')]


def compute_metrics(traj: Trajectories, exp: Experiments, params: SharkParameters) -> dict[str, Any]:
    """All metrics of all groups, from the sampled trajectories."""
    t = traj.t
    periods = exp.average_periods
    body_length = params.rigid_body.length
    out: dict[str, Any] = {}

    surge = []
    for case, x in _group(traj, 'surge'):
        u = x[:, 6]
        steady = metrics.period_mean(t, u, case.frequency, periods)
        surge.append({'frequency_hz': case.frequency, 'steady_speed_m_s': steady,
                      'time_to_95_s': metrics.rise_time(t, u, case.frequency, steady),
                      'settled': metrics.is_settled(t, u, case.frequency)})
    out['surge'] = surge

    speed = []
    for case, x in _group(traj, 'speed'):
        v = metrics.horizontal_speed(x)
        speed.append({'frequency_hz': case.frequency, 'offset_deg': math.degrees(case.offset),
                      'mean_speed_m_s': metrics.period_mean(t, v, case.frequency, periods),
                      'settled': metrics.is_settled(t, v, case.frequency)})
    out['speed'] = speed
    linearity = []
    for offset in exp.speed_offsets:
        rows = [r for r in speed if math.isclose(r['offset_deg'], math.degrees(offset))]
        f = np.array([r['frequency_hz'] for r in rows])
        v = np.array([r['mean_speed_m_s'] for r in rows])
        slope, intercept, r2 = metrics.linear_fit_r2(f, v)
        linearity.append({'offset_deg': math.degrees(offset), 'slope_m': slope,
                          'intercept_m_s': intercept, 'r2': r2})
    out['speed_linearity'] = linearity

    turning = []
    for case, x in _group(traj, 'turning'):
        window = metrics.period_window(t, case.frequency, periods)
        circle = metrics.turning_circle(t, x, case.frequency, exp.turning_fit_from)
        yaw_rate = float(np.mean(x[window, 11]))
        speed_mean = float(np.mean(metrics.horizontal_speed(x)[window]))
        turning.append({'frequency_hz': case.frequency, 'offset_deg': math.degrees(case.offset),
                        'radius_m': circle.radius, 'radius_body_lengths': circle.radius / body_length,
                        'yaw_rate_deg_s': math.degrees(yaw_rate), 'speed_m_s': speed_mean,
                        'radius_from_rates_m': speed_mean / abs(yaw_rate) if yaw_rate else math.inf})
    out['turning'] = turning

    diving = []
    for case, x in _group(traj, 'diving'):
        z_dot = metrics.depth_rate(t, x)
        diving.append({'frequency_hz': case.frequency, 'fin_angle_deg': math.degrees(case.fin_angle),
                       'diving_velocity_m_s': metrics.period_mean(t, z_dot, case.frequency, periods),
                       'surge_speed_m_s': metrics.period_mean(t, x[:, 6], case.frequency, periods)})
    out['diving'] = diving

    ((case, x),) = _group(traj, 'spiral')
    window = metrics.period_window(t, case.frequency, periods)
    circle = metrics.turning_circle(t, x, case.frequency, exp.turning_fit_from)
    out['spiral'] = {
        'frequency_hz': case.frequency, 'offset_deg': math.degrees(case.offset),
        'fin_angle_deg': math.degrees(case.fin_angle),
        'speed_m_s': float(np.mean(np.linalg.norm(x[window, 6:9], axis=1))),
        'descent_rate_m_s': metrics.period_mean(t, metrics.depth_rate(t, x), case.frequency, periods),
        'radius_m': circle.radius,
        'yaw_rate_deg_s': math.degrees(float(np.mean(x[window, 11]))),
        'depth_at_end_m': float(x[-1, 2]),
    }

    level = []
    for case, x in _group(traj, LEVEL) + _group(traj, f'{SIX_DOF}/{LEVEL}'):
        level.append({'dofs': case.dofs.name.lower(), 'frequency_hz': case.frequency,
                      'fin_angle_deg': math.degrees(case.fin_angle),
                      'speed_m_s': metrics.period_mean(t, metrics.horizontal_speed(x), case.frequency, periods),
                      'depth_rate_m_s': metrics.period_mean(t, metrics.depth_rate(t, x), case.frequency, periods),
                      'pitch_deg': math.degrees(metrics.period_mean(t, x[:, 4], case.frequency, periods))})
    out[LEVEL] = level

    six_dof = []
    for case, x in _group(traj, SIX_DOF):
        finite = bool(np.all(np.isfinite(x)))
        six_dof.append({'case': case.name.removeprefix(SIX_DOF + '/'),
                        'max_abs_roll_deg': math.degrees(float(np.max(np.abs(x[:, 3])))),
                        'max_abs_pitch_deg': math.degrees(float(np.max(np.abs(x[:, 4])))),
                        'final_pitch_deg': math.degrees(float(x[-1, 4])),
                        'finite': finite})
    out[SIX_DOF] = six_dof
    return out


def _fmt(value: float, digits: int = 2) -> str:
    return 'n/a' if not math.isfinite(value) else f'{value:.{digits}f}'


def _turn(result: dict[str, Any], frequency: float, offset: float) -> dict[str, Any]:
    row: dict[str, Any] = next(r for r in result['turning']
                               if r['frequency_hz'] == frequency and r['offset_deg'] == offset)
    return row


def _dive(result: dict[str, Any], frequency: float, fin: float) -> float:
    return float(next(r['diving_velocity_m_s'] for r in result['diving']
                      if r['frequency_hz'] == frequency and r['fin_angle_deg'] == fin))


def _level(result: dict[str, Any], dofs: DofSet) -> dict[str, Any] | None:
    return next((r for r in result[LEVEL] if r['dofs'] == dofs.name.lower()), None)


def fin_drag_at(params: SharkParameters, angle: float, speed: float = 1.0) -> float:
    """Drag (N) of both pectoral fins at ``angle`` (rad) by the paper's fit, at ``speed`` (m/s)."""
    fin = params.pectoral_fins
    c_drag = (fin.drag_quadratic * angle + fin.drag_linear) * angle + fin.drag_at_zero
    return 2.0 * 0.5 * params.environment.rho * fin.area * speed**2 * c_drag


def comparison_table(results: dict[str, dict[str, Any]], params: SharkParameters) -> str:
    """Markdown setting the paper, the ``paper`` formulation and the ``emulator`` one side by side, with reasons."""
    pap, emu = results[FormulationName.PAPER.value], results[FormulationName.EMULATOR.value]
    paper_length = params.link_length(FormulationName.PAPER)
    emulator_length = params.link_length(FormulationName.EMULATOR)
    both = (pap, emu)
    cruise = [max(r['surge'], key=lambda row: row['frequency_hz']) for r in both]
    lin0 = [next(row for row in r['speed_linearity'] if row['offset_deg'] == 0.0) for r in both]
    turns = emu['turning']
    low_f = min(r['frequency_hz'] for r in turns)
    high_f = max(r['frequency_hz'] for r in turns)
    max_off = max(r['offset_deg'] for r in turns)
    tight_low = [_turn(r, low_f, max_off) for r in both]
    tight_high = [_turn(r, high_f, max_off) for r in both]
    top_f = max(r['frequency_hz'] for r in emu['speed'])
    top = [{row['offset_deg']: row['mean_speed_m_s'] for row in r['speed'] if row['frequency_hz'] == top_f}
           for r in both]
    top_off = max(top[0])
    dive_f = max(r['frequency_hz'] for r in emu['diving'])
    dive_a = max(r['fin_angle_deg'] for r in emu['diving'])
    dives = [_dive(r, dive_f, dive_a) for r in both]
    rises = [_dive(r, dive_f, 0.0) for r in both]
    spirals = [r['spiral'] for r in both]
    worst_pitch = max(emu[SIX_DOF], key=lambda r: r['max_abs_pitch_deg'])
    worst_roll = max(emu[SIX_DOF], key=lambda r: r['max_abs_roll_deg'])
    hull_drag = -(params.damping.X_u + params.damping.X_uu)  # N at 1 m/s
    rest_drag = fin_drag_at(params, 0.0)
    trim = zero_lift_fin_angle(params)
    trim_delta = fin_drag_at(params, trim) - rest_drag
    level_paper = _level(pap, DofSet.FROZEN_ROLL_PITCH)
    level_frozen = _level(emu, DofSet.FROZEN_ROLL_PITCH)
    level_free = _level(emu, DofSet.FULL)

    def row(quantity: str, paper: str, values: Sequence[str], note: str) -> str:
        return f'| {quantity} | {paper} | {values[0]} | {values[1]} | {note} |'

    lines = [
        '# Reproduction of the paper\'s experiments: the paper, its model, and the emulator',
        '',
        'Metrics are period-averaged over the last whole gait periods of each run, from the',
        'simulated trajectories. Horizontal groups use surge, sway and yaw only; the vertical',
        'groups freeze roll and pitch, as the paper did, in both formulations, so the columns',
        'differ by the physics alone. `paper`: the published equations with the errata fixed',
        '(fin forces from the geometric fin angle, the fins\' whole drag on top of Table 2,',
        'the Lighthill reactive tail alone, no stabilizer, no free surface). `emulator`: the',
        'simulator\'s physics (fins on their local angle of attack adding C_D(a) - C_D(0), the',
        'aft stabilizer, the free surface), the one that must stay upright in 6-DOF. Each has',
        'its own calibrated tail link length: '
        f'`paper` {paper_length:.4f} m, `emulator` {emulator_length:.4f} m.',
        '',
        '| quantity | paper | `paper` formulation | `emulator` formulation | why they differ |',
        '|---|---|---|---|---|',
        row(f'cruise speed at {cruise[1]["frequency_hz"]:g} Hz, offset 0', f'{PAPER_CRUISE_SPEED} m/s',
            [f'{_fmt(c["steady_speed_m_s"], 3)} m/s' for c in cruise],
            'the calibration target of each. The `paper` fins add their rest drag '
            f'{rest_drag:.2f} N at 1 m/s to the hull\'s {hull_drag:.2f} N; no link length reaches '
            '1.05 m/s against it, so its calibration takes the fastest, '
            f'{paper_length:.3f} m (three links longer than the robot)'),
        row('time to 95 % of cruise speed', f'about {PAPER_CRUISE_TIME:g} s',
            [f'{_fmt(c["time_to_95_s"], 1)} s' for c in cruise],
            'not tuned; the surge mass is the same, the drag at speed and the tail differ'),
        row('speed linear in frequency (offset 0)', 'linear', [f'R^2 = {r["r2"]:.4f}' for r in lin0],
            'thrust grows with f^2 and drag with u^2 in both'),
        row(f'offset lowers speed ({top_f:g} Hz, 0 vs {top_off:g} deg)', 'a little',
            [f'{_fmt(t[0.0])} vs {_fmt(t[top_off])} m/s' for t in top],
            'the bent tail turns part of the thrust sideways'),
        row(f'turning radius ({low_f:g} Hz, {max_off:g} deg)', f'{PAPER_MIN_RADIUS_BL} BL',
            [f'{_fmt(t["radius_body_lengths"])} BL' for t in tight_low],
            'both turn on the reactive tail alone; see below and docs/turning.md'),
        row(f'turning radius ({high_f:g} Hz, {max_off:g} deg)', f'larger than at {low_f:g} Hz',
            [f'{_fmt(t["radius_body_lengths"])} BL' for t in tight_high],
            'reversed in both: the reactive yaw moment grows with f^2, the speed with f'),
        row(f'yaw rate ({low_f:g} / {high_f:g} Hz, {max_off:g} deg)', 'rises with offset',
            [f'{_fmt(a["yaw_rate_deg_s"], 1)} / {_fmt(b["yaw_rate_deg_s"], 1)} deg/s'
             for a, b in zip(tight_low, tight_high, strict=True)],
            f'the `paper` tail is {paper_length / emulator_length:.1f} times longer: '
            'a larger reactive yaw moment'),
        row(f'diving velocity ({dive_f:g} Hz, fins {dive_a:g} deg)', 'grows with fin angle',
            [f'{_fmt(d, 3)} m/s' for d in dives],
            'the `paper` lift keeps the geometric angle however fast the shark sinks; the '
            '`emulator` fins lose the flow angle atan(w/u) and the stabilizer damps the heave'),
        row(f'rise with the fins at 0 ({dive_f:g} Hz)', 'slow rise (C_L(0) < 0)', [f'{_fmt(r, 3)} m/s' for r in rises],
            'lift -0.198 at 0 deg in both; the emulator\'s stabilizer damps the heave'),
        row('spiral (0.5 Hz, 10 deg, fins 30 deg): descent, radius', 'a descending helix',
            [f'{_fmt(sp["descent_rate_m_s"], 3)} m/s, {_fmt(sp["radius_m"], 1)} m' for sp in spirals],
            'as the dive and the turn above'),
        row('trimmed level cruise (fins at zero lift), roll and pitch frozen', 'not studied',
            [f'{_fmt(lv["speed_m_s"], 3)} m/s' if lv else 'n/a' for lv in (level_paper, level_frozen)],
            'see "The level-cruise point" below'),
        row('attitude in 6-DOF, worst case', 'not studied (frozen)',
            ['not run: unstable in pitch (model notes section 3)',
             f'pitch {worst_pitch["max_abs_pitch_deg"]:.1f} deg ({worst_pitch["case"]}), '
             f'roll {worst_roll["max_abs_roll_deg"]:.1f} deg ({worst_roll["case"]})'],
            'bounds: 30 deg pitch, 5 deg roll'),
        '',
        '## Why the turning results differ from the paper',
        '',
        'In the published model the offset acts only through the tail\'s reactive force,',
        'whose mean yaw moment grows with the square of the tail-beat frequency, while the',
        'speed grows about linearly with it. Against the large constant yaw damping N_r the',
        'yaw rate therefore grows faster than the speed, and the radius U/r shrinks as the',
        f'frequency rises: at {max_off:g} deg the `emulator` turns at '
        f'{_fmt(tight_low[1]["radius_body_lengths"], 1)} BL at {low_f:g} Hz and '
        f'{_fmt(tight_high[1]["radius_body_lengths"], 1)} BL at {high_f:g} Hz, the `paper` '
        f'formulation at {_fmt(tight_low[0]["radius_body_lengths"], 1)} and '
        f'{_fmt(tight_high[0]["radius_body_lengths"], 1)} BL: both the opposite of the paper\'s trend.',
        f'Reaching 1.4 BL at {low_f:g} Hz would take a yaw rate '
        f'{tight_low[1]["radius_body_lengths"] / PAPER_MIN_RADIUS_BL:.0f} (`emulator`) and '
        f'{tight_low[0]["radius_body_lengths"] / PAPER_MIN_RADIUS_BL:.0f} (`paper`) times larger. Nothing was',
        'tuned to close the gap. docs/turning.md measures the physics the reactive force',
        'leaves out (the tail\'s cross-flow drag, the trailing-edge momentum flux, derivatives',
        'that scale with speed) and why the emulator does not adopt it yet.',
        '',
        '## The level-cruise point',
        '',
        'The calibration runs surge-sway-yaw with the fins at 0 deg. Held level in 6-DOF the',
        f'shark needs its fins at the zero-lift angle -C_L(0)/C_L\' = {math.degrees(trim):.1f} deg',
        '(at 0 deg they lift it), and the paper\'s drag fit C_D = 1.125 a^2 - 0.328 a + 0.074',
        f'is lower there than at 0 deg: by {-trim_delta:.2f} N for both fins at 1 m/s, against the',
        f'hull\'s {hull_drag:.2f} N. Less drag at the same thrust gives a faster cruise at 1.2 Hz:',
        f'{_fmt(level_free["speed_m_s"], 3) if level_free else "n/a"} m/s in 6-DOF '
        f'(pitch {_fmt(level_free["pitch_deg"], 1) if level_free else "n/a"} deg, depth rate '
        f'{_fmt(level_free["depth_rate_m_s"], 3) if level_free else "n/a"} m/s) and '
        f'{_fmt(level_frozen["speed_m_s"], 3) if level_frozen else "n/a"} m/s with roll and pitch frozen, '
        f'against the calibrated {_fmt(cruise[1]["steady_speed_m_s"], 3)} m/s at 0 deg (the `paper` formulation: '
        f'{_fmt(level_paper["speed_m_s"], 3) if level_paper else "n/a"} m/s against '
        f'{_fmt(cruise[0]["steady_speed_m_s"], 3)}). This is the figure the main job\'s cruise phase shows; it',
        'follows from the CFD fit (its minimum is at 8.4 deg), not from a tuning, and the',
        'mission summary prints the batch model\'s figure beside each measured one.',
    ]
    return '\n'.join(lines) + '\n'


def _json_default(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f'not JSON serializable: {type(value).__name__}')


def finite_or_none(node: object) -> object:
    """JSON has no NaN or infinity: write them as null."""
    if isinstance(node, float) and not math.isfinite(node):
        return None
    if isinstance(node, dict):
        return {k: finite_or_none(v) for k, v in node.items()}
    if isinstance(node, list):
        return [finite_or_none(v) for v in node]
    return node


Drawing = tuple[str, tuple[Any, ...]]  # a function of the drawing module by name, and its arguments
COMPARISON_FIGURE = 'formulations_compared.png'  # beside metrics.json: the formulations side by side


class DrawingWorkers:
    """Processes that draw the figures, started before the batch runs.

    matplotlib is single-threaded and slow to import (half a second). One worker is
    forked and imports the drawing module while the parent loads and starts the batch,
    mostly on one core; then it forks the other workers from itself, so the module is
    imported once and no third process competes with the parent's start for the two
    cores. Each worker then waits for its share of the drawings, sent as a function's
    name in that module and its arguments (pickled: the parent never imports
    matplotlib). Where fork is unavailable the parent draws them itself. Use as a
    context manager: leaving it stops the workers that were given nothing.

    Args:
        module: The drawing module, imported by the first worker before it forks the others.
        count: Workers (the machine's two cores).

    """

    def __init__(self, module: str = 'shark_sim.figures', count: int = 2) -> None:
        self._module = module
        self._process: Any = None  # the first worker; the others are its children
        self._pipes: list[Any] = []  # the parent's end of each worker's pipe, the first worker's first
        if 'fork' not in multiprocessing.get_all_start_methods():
            return
        context = multiprocessing.get_context('fork')
        pairs = [context.Pipe() for _ in range(count)]
        self._process = context.Process(target=_first_worker, args=([theirs for _, theirs in pairs], module),
                                        daemon=True)
        self._process.start()
        for _, theirs in pairs:
            theirs.close()
        self._pipes = [mine for mine, _ in pairs]

    def __enter__(self) -> DrawingWorkers:
        return self

    def __exit__(self, *exc_info: object) -> None:
        for pipe in self._pipes:
            with contextlib.suppress(OSError):  # a worker that is gone
                pipe.send(None)  # nothing to draw: stop
            pipe.close()
        self._pipes = []
        if self._process is not None:
            self._process.join(timeout=30.0)
            if self._process.is_alive():
                self._process.terminate()
                self._process.join()
            self._process = None

    def draw(self, drawings: Sequence[Drawing]) -> None:
        """Draw ``drawings``, shared round the workers, and wait for them all.

        Raises:
            RuntimeError: a worker failed (its traceback is on stderr); the others' drawings still land.

        """
        if self._process is None:
            _draw(self._module, drawings)
            return
        count = len(self._pipes)
        for k, pipe in enumerate(self._pipes):
            with contextlib.suppress(OSError):  # a worker that is gone: the first worker's exit code says so
                pipe.send(list(drawings[k::count]))
            pipe.close()
        self._pipes = []
        process, self._process = self._process, None
        process.join()
        if process.exitcode != 0:
            msg = f'figures: a drawing process failed with exit code {process.exitcode}'
            raise RuntimeError(msg)


def _first_worker(pipes: list[Any], module_name: str) -> None:
    """The first drawing worker: import the module, fork a worker for each pipe after the first (they inherit
    the import), draw what arrives on the first; exit 1 if any of them failed."""
    importlib.import_module(module_name)
    children = []
    for pipe in pipes[1:]:
        pid = os.fork()
        if pid == 0:  # a worker of its own: never returns into this function's caller
            for other in pipes:
                if other is not pipe:
                    other.close()
            os._exit(_draw_sent(pipe, module_name))
        children.append(pid)
    for pipe in pipes[1:]:
        pipe.close()
    status = _draw_sent(pipes[0], module_name)
    for pid in children:
        _, wait_status = os.waitpid(pid, 0)
        if os.waitstatus_to_exitcode(wait_status) != 0:
            status = 1
    sys.exit(status)


def _draw_sent(pipe: Any, module_name: str) -> int:
    """Draw what arrives on ``pipe`` (None: nothing); the exit status, 1 with the traceback on stderr if a drawing
    failed."""
    try:
        _draw(module_name, pipe.recv() or ())
    except Exception:  # any failure of a drawing fails the run; the traceback says which
        traceback.print_exc()
        sys.stderr.flush()
        return 1
    finally:
        pipe.close()
    return 0


def _draw(module_name: str, drawings: Sequence[Drawing]) -> None:
    """Call each drawing's function of the module with its arguments."""
    module = importlib.import_module(module_name)
    for name, args in drawings:
        getattr(module, name)(*args)


def run(out_dir: Path, params: SharkParameters, exp: Experiments, quiet: bool = False,
        dask: Any = None) -> dict[str, Any]:
    """Simulate both formulations, compute the metrics and write every artefact into ``out_dir``.

    ``dask`` (a dask.distributed Client) runs the batch on its cluster instead of in
    this process: the same trajectories, chunks of cases on the workers.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    with DrawingWorkers() as workers:
        results, record = _simulate_and_draw(out_dir, params, exp, workers, quiet, dask)
    (out_dir / 'comparison.md').write_text(comparison_table(results, params), encoding='utf-8')
    results['run'] = record
    with (out_dir / 'metrics.json').open('w', encoding='utf-8') as stream:
        json.dump(finite_or_none(results), stream, indent=2, default=_json_default)
    return results


def _simulate_and_draw(out_dir: Path, params: SharkParameters, exp: Experiments, workers: DrawingWorkers,
                       quiet: bool, dask: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """:func:`run`'s batch, metrics and figures: each formulation's results, and the run's record."""
    trim = zero_lift_fin_angle(params)
    groups = {f: build_cases(exp, f, params.formulations.get(f).six_dof, trim) for f in FORMULATIONS}
    cases = [case for group in groups.values() for case in group]
    progress = None if quiet else ProgressBar(f'simulating {len(cases)} cases')
    start = time.monotonic()
    if dask is None:
        traj = simulate(params, cases, exp.duration, exp.dt, exp.sample_period, progress)
    else:
        from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only when asked for

        traj = distributed.simulate_on(dask, params, cases, exp.duration, exp.dt, exp.sample_period,
                                       label=None if quiet else f'simulating {len(cases)} cases on Dask')
    sim_seconds = time.monotonic() - start
    results: dict[str, Any] = {}
    drawings: list[Drawing] = []
    first = 0
    for formulation, group in groups.items():
        part = _subset(traj, first, len(group))
        first += len(group)
        result = compute_metrics(part, exp, params)
        result['link_length_m'] = params.link_length(formulation)
        results[formulation.value] = result
        folder = out_dir / formulation.value
        folder.mkdir(exist_ok=True)
        drawings.append(('write_all', (folder, part, result)))
    drawings.append(('write_comparison', (out_dir / COMPARISON_FIGURE, results)))
    workers.draw(drawings)
    return results, {'cases': len(cases), 'duration_s': exp.duration, 'dt_s': exp.dt,
                     'case_steps': len(cases) * round(exp.duration / exp.dt), 'wall_time_s': sim_seconds}


def default_experiment_file() -> Path:
    """The packaged ``config/experiments.yaml`` of shark_sim."""
    return share_directory('shark_sim', 'config/experiments.yaml') / 'config' / 'experiments.yaml'


def add_input_arguments(parser: argparse.ArgumentParser) -> None:
    """The options every command reading the parameter and experiment files takes."""
    add_robot_parameters_argument(parser)
    parser.add_argument('--experiments', type=Path, default=None, help='experiment file')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')


def load_inputs(prog: str, params_files: Sequence[Path],
                experiments_file: Path | None) -> tuple[SharkParameters, Experiments] | None:
    """Load the parameter files (base, overlays) and the experiment file for a command; report errors, return None."""
    try:
        params = load_parameter_files(params_files)
        return params, load_experiments(experiments_file or default_experiment_file(), params)
    except (ParameterError, ExperimentError, OSError) as err:
        print(f'{prog}: {err}', file=sys.stderr)
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the process exit status."""
    parser = argparse.ArgumentParser(prog='shark-reproduce', description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=Path('out/reproduction'),
                        help='output folder (default: %(default)s)')
    add_input_arguments(parser)
    parser.add_argument('--dask', action='store_true',
                        help='run the batch on a local Dask cluster (opt-in: its start-up costs seconds)')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='run the batch on the Dask cluster of this scheduler (implies --dask)')
    parser.add_argument('--workers', type=int, default=2, help='workers of the local Dask cluster')
    args = parser.parse_args(argv)
    inputs = load_inputs(parser.prog, args.params, args.experiments)
    if inputs is None:
        return 2
    params, exp = inputs
    start = time.monotonic()
    if args.dask or args.scheduler:
        from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only when asked for

        with distributed.client(args.scheduler, args.workers) as dask:
            results = run(args.out, params, exp, args.quiet, dask)
    else:
        results = run(args.out, params, exp, args.quiet)
    cruises = ', '.join(
        f'{f.value} {max(results[f.value]["surge"], key=lambda r: r["frequency_hz"])["steady_speed_m_s"]:.3f}'
        for f in FORMULATIONS)
    print(f'{results["run"]["cases"]} cases, {results["run"]["case_steps"]:.3g} case-steps in '
          f'{time.monotonic() - start:.1f} s; cruise at {params.gait.max_frequency:g} Hz (m/s): {cruises}')
    print(f'wrote {args.out}/metrics.json, {args.out}/comparison.md and figures in '
          + ', '.join(f'{args.out}/{f.value}/' for f in FORMULATIONS))
    return 0


if __name__ == '__main__':
    sys.exit(main())
