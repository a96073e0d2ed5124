"""shark-reproduce: the paper's five experiment groups as one batch.

Runs every case of ``config/experiments.yaml`` with the paper's restrictions
(surge-sway-yaw for the horizontal groups, roll and pitch frozen for the vertical
ones), and every case again in full 6-DOF to check the attitude stays bounded.
Writes ``metrics.json``, figures mirroring the paper's Figs. 8-14 and
``comparison.md`` into the output folder.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from shark_description.errors import ParameterError
from shark_description.parameters import SharkParameters, add_robot_parameters_argument, load_parameter_files
from shark_description.share import share_directory
from shark_sim import metrics
from shark_sim.batch import Case, Trajectories, simulate
from shark_sim.model.vehicle import DofSet
from shark_sim.progress import ProgressBar

# Published figures the reproduction is compared with (model notes section 8).
PAPER_CRUISE_SPEED = 1.05  # m/s at 1.2 Hz, offset 0 (paper Fig. 8)
PAPER_CRUISE_TIME = 10.0  # s to reach it, "about 10 s" (paper Fig. 8)
PAPER_MIN_RADIUS_BL = 1.4  # body lengths at 0.2 Hz, 12 deg offset (paper Fig. 10)
SIX_DOF = 'six_dof'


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


def build_cases(exp: Experiments) -> list[Case]:
    """Every case with the paper's restrictions, then each again in 6-DOF."""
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
    full = [Case(f'{SIX_DOF}/{c.name}', c.frequency, c.offset, c.fin_angle, DofSet.FULL) for c in cases]
    return cases + full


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


def comparison_table(result: dict[str, Any], params: SharkParameters) -> str:
    """Markdown comparing our figures with the paper's, with the reasons for gaps."""
    cruise = max(result['surge'], key=lambda r: r['frequency_hz'])
    lin0 = next(r for r in result['speed_linearity'] if r['offset_deg'] == 0.0)
    turns = result['turning']
    low_f = min(r['frequency_hz'] for r in turns)
    high_f = max(r['frequency_hz'] for r in turns)
    max_off = max(r['offset_deg'] for r in turns)
    tight_low = next(r for r in turns if r['frequency_hz'] == low_f and r['offset_deg'] == max_off)
    tight_high = next(r for r in turns if r['frequency_hz'] == high_f and r['offset_deg'] == max_off)
    speed_rows = result['speed']
    top_f = max(r['frequency_hz'] for r in speed_rows)
    top = {r['offset_deg']: r['mean_speed_m_s'] for r in speed_rows if r['frequency_hz'] == top_f}
    worst_attitude = max(result[SIX_DOF], key=lambda r: r['max_abs_pitch_deg'])
    lines = [
        '# Reproduction of the paper\'s experiments',
        '',
        'Metrics are period-averaged over the last whole gait periods of each run, from the',
        'simulated trajectories. Horizontal groups use surge, sway and yaw only; the vertical',
        'groups freeze roll and pitch, as the paper did. Tail link length',
        f'{params.tail.link_length:.4f} m is the one calibrated value (shark-calibrate).',
        '',
        '| quantity | paper | this model | note |',
        '|---|---|---|---|',
        f'| cruise speed at {cruise["frequency_hz"]:g} Hz, offset 0 | {PAPER_CRUISE_SPEED} m/s | '
        f'{_fmt(cruise["steady_speed_m_s"], 3)} m/s | the calibration target |',
        f'| time to 95 % of cruise speed | about {PAPER_CRUISE_TIME:g} s | '
        f'{_fmt(cruise["time_to_95_s"], 1)} s | not tuned; follows from the surge mass and drag |',
        f'| speed linear in frequency (offset 0) | linear | R^2 = {lin0["r2"]:.4f} | '
        'thrust grows with f^2 and drag with u^2 |',
        f'| offset lowers speed ({top_f:g} Hz, 0 vs {max(top):g} deg) | a little | '
        f'{_fmt(top[0.0])} vs {_fmt(top[max(top)])} m/s | the bent tail turns part of the thrust sideways |',
        f'| smallest turning radius ({low_f:g} Hz, {max_off:g} deg) | {PAPER_MIN_RADIUS_BL} BL | '
        f'{_fmt(tight_low["radius_body_lengths"])} BL | see below |',
        f'| radius at {high_f:g} Hz, {max_off:g} deg | larger than at {low_f:g} Hz | '
        f'{_fmt(tight_high["radius_body_lengths"])} BL | the trend with frequency is reversed, see below |',
        f'| attitude in 6-DOF (worst case) | not studied (frozen) | '
        f'{worst_attitude["max_abs_pitch_deg"]:.1f} deg pitch | {worst_attitude["case"]} |',
        '',
        '## Why the turning results differ',
        '',
        'In the published model the offset acts only through the tail\'s reactive force,',
        'whose mean yaw moment grows with the square of the tail-beat frequency, while the',
        'speed grows about linearly with it. Against the large linear yaw damping N_r the',
        'yaw rate therefore grows faster than the speed, and the radius U/r shrinks as the',
        f'frequency rises: at {max_off:g} deg it is {_fmt(tight_low["radius_body_lengths"], 1)} BL at '
        f'{low_f:g} Hz and {_fmt(tight_high["radius_body_lengths"], 1)} BL at {high_f:g} Hz, the',
        'opposite of the paper\'s trend. Reaching the paper\'s 1.4 BL at the lowest',
        f'frequency would take a yaw rate about {tight_low["radius_body_lengths"] / PAPER_MIN_RADIUS_BL:.0f} '
        'times larger, which the reactive force',
        'cannot give with the published amplitudes and damping. Nothing was tuned to close',
        'the gap. The spiral (radius '
        f'{_fmt(result["spiral"]["radius_m"], 1)} m) covers only part of a turn in the run, for the same reason.',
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


def run(out_dir: Path, params: SharkParameters, exp: Experiments, quiet: bool = False,
        dask: Any = None) -> dict[str, Any]:
    """Simulate, compute the metrics and write every artefact into ``out_dir``.

    ``dask`` (a dask.distributed Client) runs the batch on its cluster instead of in
    this process: the same trajectories, chunks of cases on the workers.
    """
    from shark_sim import figures  # noqa: PLC0415 - matplotlib is slow to import; only here

    out_dir.mkdir(parents=True, exist_ok=True)
    cases = build_cases(exp)
    progress = None if quiet else ProgressBar(f'simulating {len(cases)} cases')
    start = time.monotonic()
    if dask is None:
        traj = simulate(params, cases, exp.duration, exp.dt, exp.sample_period, progress)
    else:
        from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only when asked for

        traj = distributed.simulate_on(dask, params, cases, exp.duration, exp.dt, exp.sample_period,
                                       label=None if quiet else f'simulating {len(cases)} cases on Dask')
    sim_seconds = time.monotonic() - start
    result = compute_metrics(traj, exp, params)
    result['run'] = {'cases': len(cases), 'duration_s': exp.duration, 'dt_s': exp.dt,
                     'case_steps': len(cases) * round(exp.duration / exp.dt),
                     'wall_time_s': sim_seconds, 'link_length_m': params.tail.link_length}
    with (out_dir / 'metrics.json').open('w', encoding='utf-8') as stream:
        json.dump(finite_or_none(result), stream, indent=2, default=_json_default)
    (out_dir / 'comparison.md').write_text(comparison_table(result, params), encoding='utf-8')
    figures.write_all(out_dir, traj, result)
    return result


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
            result = run(args.out, params, exp, args.quiet, dask)
    else:
        result = run(args.out, params, exp, args.quiet)
    cruise = max(result['surge'], key=lambda r: r['frequency_hz'])
    print(f'{result["run"]["cases"]} cases, {result["run"]["case_steps"]:.3g} case-steps in '
          f'{time.monotonic() - start:.1f} s; cruise {cruise["steady_speed_m_s"]:.3f} m/s at '
          f'{cruise["frequency_hz"]:g} Hz')
    print(f'wrote {args.out}/metrics.json, {args.out}/comparison.md and figures in {args.out}/')
    return 0


if __name__ == '__main__':
    sys.exit(main())
