"""shark-turning: which physics makes a tail-offset turn tight at low frequency (docs/turning.md).

Each candidate is the emulator's formulation with some of the tail-flow switches of
the parameter set on: the resistive cross flow of the tail links and caudal fin, the
trailing-edge momentum flux of large-amplitude elongated-body theory, and
hydrodynamic derivatives that scale with speed. Each is calibrated on its own
(its link length for 1.05 m/s at 1.2 Hz, as shark-calibrate does), then turns at
the paper's frequencies and offsets in surge-sway-yaw, and runs a set of the
hardest cases in 6-DOF for the attitude. Writes ``turning.json``, ``turning.md``
(the tables) and PNG plots into the output folder. Nothing is tuned to the paper's
1.4 body lengths.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from shark_description.parameters import SharkParameters
from shark_sim import metrics
from shark_sim.batch import Case, simulate
from shark_sim.calibrate import calibrate_link_length
from shark_sim.model.vehicle import DofSet
from shark_sim.reproduce import (
    EXPERIMENT_TAIL,
    PAPER_CRUISE_SPEED,
    PAPER_MIN_RADIUS_BL,
    Experiments,
    add_input_arguments,
    finite_or_none,
    load_inputs,
)

# The attitude bounds the emulator must keep in 6-DOF (issue 10).
MAX_PITCH_DEG = 30.0
MAX_ROLL_DEG = 5.0


@dataclass(frozen=True)
class Candidate:
    """One combination of the turning physics: its label and the formulation switches it turns on."""

    label: str
    cross_flow: bool = False
    trailing_edge: bool = False
    speed_scaled: bool = False

    def parameters(self, params: SharkParameters, link_length: float | None = None) -> SharkParameters:
        """The parameter set whose emulator formulation has this candidate's switches (and link length)."""
        emulator = replace(params.formulations.emulator, tail_cross_flow=self.cross_flow,
                           tail_trailing_edge=self.trailing_edge, speed_scaled_derivatives=self.speed_scaled)
        tail = params.tail if link_length is None else replace(params.tail, link_length=link_length)
        return replace(params, tail=tail, formulations=replace(params.formulations, emulator=emulator))


CANDIDATES = (
    Candidate('reactive alone (emulator, paper)'),
    Candidate('A: + cross flow', cross_flow=True),
    Candidate('B: + trailing-edge flux', trailing_edge=True),
    Candidate('C: + speed-scaled derivatives', speed_scaled=True),
    Candidate('A + C', cross_flow=True, speed_scaled=True),
    Candidate('B + C', trailing_edge=True, speed_scaled=True),
    Candidate('A + B + C', cross_flow=True, trailing_edge=True, speed_scaled=True),
)


def attitude_cases(exp: Experiments) -> list[Case]:
    """The 6-DOF cases that load the attitude most: every turn, the steepest dives, the slowest cruises."""
    top = max(exp.diving_frequencies)
    tail = EXPERIMENT_TAIL
    cases = [Case(f'turning/f{f:g}_o{math.degrees(o):g}', f, o, actuation=tail) for f in exp.turning_frequencies
             for o in exp.turning_offsets]
    cases += [Case(f'diving/f{top:g}_a{math.degrees(a):g}', top, 0.0, a, actuation=tail)
              for a in exp.diving_fin_angles]
    cases += [Case(f'speed/f{f:g}_o0', f, actuation=tail) for f in sorted(exp.speed_frequencies)[:2]]
    cases.append(Case('spiral', exp.spiral_frequency, exp.spiral_offset, exp.spiral_fin_angle, actuation=tail))
    return cases


def study(params: SharkParameters, exp: Experiments, candidates: Sequence[Candidate] = CANDIDATES,
          quiet: bool = False) -> list[dict[str, Any]]:
    """Calibrate, turn and check the attitude of every candidate; one result row each."""
    body_length = params.rigid_body.length
    frequency = params.gait.max_frequency
    rows = []
    for candidate in candidates:
        start = time.monotonic()
        length = calibrate_link_length(candidate.parameters(params), PAPER_CRUISE_SPEED, frequency, exp.duration,
                                       exp.dt, exp.sample_period, exp.average_periods, quiet=True)
        variant = candidate.parameters(params, length)
        turns = [Case(f'turn/{f:g}/{math.degrees(o):g}', f, o, dofs=DofSet.HORIZONTAL,
                      actuation=EXPERIMENT_TAIL) for f in exp.turning_frequencies
                 for o in exp.turning_offsets]
        free = attitude_cases(exp)
        traj = simulate(variant, turns + free, exp.duration, exp.dt, exp.sample_period)
        radius: dict[str, dict[str, float]] = {}
        yaw: dict[str, dict[str, float]] = {}
        for i, case in enumerate(turns):
            circle = metrics.turning_circle(traj.t, traj.x[i], case.frequency, exp.turning_fit_from)
            window = metrics.period_window(traj.t, case.frequency, exp.average_periods)
            key_f, key_o = f'{case.frequency:g}', f'{math.degrees(case.offset):g}'
            radius.setdefault(key_f, {})[key_o] = circle.radius / body_length
            yaw.setdefault(key_f, {})[key_o] = math.degrees(float(np.mean(traj.x[i, window, 11])))
        attitude: list[dict[str, Any]] = []
        for j, case in enumerate(free):
            x = traj.x[len(turns) + j]
            attitude.append({'case': case.name, 'max_abs_roll_deg': math.degrees(float(np.max(np.abs(x[:, 3])))),
                             'max_abs_pitch_deg': math.degrees(float(np.max(np.abs(x[:, 4])))),
                             'finite': bool(np.all(np.isfinite(x)))})
        worst_roll = max(attitude, key=lambda r: r['max_abs_roll_deg'])
        worst_pitch = max(attitude, key=lambda r: r['max_abs_pitch_deg'])
        bounded = all(r['finite'] and r['max_abs_roll_deg'] < MAX_ROLL_DEG
                      and r['max_abs_pitch_deg'] < MAX_PITCH_DEG for r in attitude)
        rows.append({'candidate': candidate.label, 'cross_flow': candidate.cross_flow,
                     'trailing_edge': candidate.trailing_edge, 'speed_scaled': candidate.speed_scaled,
                     'link_length_m': length, 'radius_body_lengths': radius, 'yaw_rate_deg_s': yaw,
                     'worst_roll': worst_roll, 'worst_pitch': worst_pitch, 'bounded_in_6dof': bounded,
                     'attitude': attitude})
        if not quiet:
            print(f'{candidate.label}: link {length:.4f} m, {time.monotonic() - start:.1f} s', flush=True)
    return rows


def _fmt(value: float) -> str:
    return 'n/a' if not math.isfinite(value) else f'{value:.2f}'


def tables(rows: list[dict[str, Any]]) -> str:
    """Markdown: radius against offset per frequency for every candidate, then the summary."""
    lines = []
    frequencies = list(rows[0]['radius_body_lengths'])
    offsets = list(rows[0]['radius_body_lengths'][frequencies[0]])
    for f in frequencies:
        lines += [f'Turning radius (body lengths) at {f} Hz, surge-sway-yaw:', '',
                  '| candidate | ' + ' | '.join(f'{o} deg' for o in offsets) + ' |',
                  '|---|' + '---|' * len(offsets)]
        lines += [f'| {r["candidate"]} | ' + ' | '.join(_fmt(r['radius_body_lengths'][f][o]) for o in offsets) + ' |'
                  for r in rows]
        lines.append('')
    top_o = offsets[-1]
    lines += [f'Summary at {top_o} deg (paper: {PAPER_MIN_RADIUS_BL} BL at {frequencies[0]} Hz, smallest at low '
              'frequency); 6-DOF attitude over the hardest cases (bounds '
              f'{MAX_PITCH_DEG:g} deg pitch, {MAX_ROLL_DEG:g} deg roll):', '',
              '| candidate | link length (m) | ' + ' | '.join(f'{f} Hz' for f in frequencies)
              + ' | worst roll (deg) | worst pitch (deg) | bounded |',
              '|---|---|' + '---|' * len(frequencies) + '---|---|---|']
    for r in rows:
        radii = ' | '.join(_fmt(r['radius_body_lengths'][f][top_o]) for f in frequencies)
        lines.append(f'| {r["candidate"]} | {r["link_length_m"]:.4f} | {radii} | '
                     f'{r["worst_roll"]["max_abs_roll_deg"]:.1f} ({r["worst_roll"]["case"]}) | '
                     f'{r["worst_pitch"]["max_abs_pitch_deg"]:.1f} ({r["worst_pitch"]["case"]}) | '
                     f'{"yes" if r["bounded_in_6dof"] else "no"} |')
    return '\n'.join(lines) + '\n'


def plots(out_dir: Path, rows: list[dict[str, Any]]) -> list[Path]:
    """PNG: radius against offset per frequency for each candidate; radius at the largest offset against frequency."""
    import matplotlib  # noqa: PLC0415 - slow to import; only here

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    frequencies = list(rows[0]['radius_body_lengths'])
    offsets = list(rows[0]['radius_body_lengths'][frequencies[0]])
    fig, axes = plt.subplots(1, len(frequencies), figsize=(4 * len(frequencies), 4), sharey=True)
    for ax, f in zip(axes, frequencies, strict=True):
        for r in rows:
            ax.semilogy([float(o) for o in offsets], [r['radius_body_lengths'][f][o] for o in offsets], 'o-',
                        label=r['candidate'], ms=3)
        ax.axhline(PAPER_MIN_RADIUS_BL, color='k', lw=0.6, ls='--')
        ax.set(title=f'{f} Hz', xlabel='offset (deg)')
        ax.grid(alpha=0.3, which='both')
    axes[0].set_ylabel('turning radius (body lengths)')
    axes[-1].legend(fontsize=7)
    fig.suptitle('Turning radius vs offset, each candidate calibrated to 1.05 m/s at 1.2 Hz (dashed: paper 1.4 BL)')
    fig.tight_layout()
    by_offset = out_dir / 'turning_radius_vs_offset.png'
    fig.savefig(by_offset, dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    top_o = offsets[-1]
    for r in rows:
        ax.semilogy([float(f) for f in frequencies], [r['radius_body_lengths'][f][top_o] for f in frequencies],
                    'o-', label=r['candidate'])
    ax.plot([float(frequencies[0])], [PAPER_MIN_RADIUS_BL], 'k*', ms=12, label='paper (0.2 Hz)')
    ax.set(xlabel='tail-beat frequency (Hz)', ylabel='turning radius (body lengths)',
           title=f'Turning radius at {top_o} deg offset against frequency')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=7)
    fig.tight_layout()
    by_frequency = out_dir / 'turning_radius_vs_frequency.png'
    fig.savefig(by_frequency, dpi=100)
    plt.close(fig)
    return [by_offset, by_frequency]


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the process exit status."""
    parser = argparse.ArgumentParser(prog='shark-turning', description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=Path('out/turning'), help='output folder (default: %(default)s)')
    add_input_arguments(parser)
    args = parser.parse_args(argv)
    inputs = load_inputs(parser.prog, args.params, args.experiments)
    if inputs is None:
        return 2
    params, exp = inputs
    start = time.monotonic()
    rows = study(params, exp, quiet=args.quiet)
    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / 'turning.json').open('w', encoding='utf-8') as stream:
        json.dump(finite_or_none(rows), stream, indent=2)
    text = tables(rows)
    (args.out / 'turning.md').write_text(text, encoding='utf-8')
    plots(args.out, rows)
    print(text)
    print(f'{len(rows)} candidates in {time.monotonic() - start:.1f} s; wrote {args.out}/turning.json, '
          f'{args.out}/turning.md and PNG plots')
    return 0


if __name__ == '__main__':
    sys.exit(main())
