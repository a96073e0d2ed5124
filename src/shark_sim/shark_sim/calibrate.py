"""shark-calibrate: the model's one calibration, the tail link length, per formulation.

The link length is not published. It is chosen so that the cruise speed at the
top frequency, offset 0, matches the paper's figure (1.05 m/s at 1.2 Hz), with the
paper's horizontal restriction (surge, sway, yaw) and the fins at rest, exactly as
the surge group of shark-reproduce measures it. Each formulation of the parameter
set (``--formulation paper`` or ``emulator``) has its own, since their drag differs
(the paper's fins add their whole C_D(0)). Nothing else is tuned. The command
prints the value; writing it into config/shark.yaml is left to a person, so the
change shows in review.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from shark_description.parameters import FormulationName, SharkParameters
from shark_sim import metrics
from shark_sim.batch import Case, simulate
from shark_sim.model.vehicle import DofSet
from shark_sim.progress import ProgressBar
from shark_sim.reproduce import EXPERIMENT_TAIL, PAPER_CRUISE_SPEED, add_input_arguments, load_inputs


def cruise_speeds(params: SharkParameters, link_lengths: Sequence[float] | np.ndarray, frequency: float,
                  duration: float, dt: float, sample_period: float, periods: int,
                  label: str | None = None,
                  formulation: FormulationName = FormulationName.EMULATOR) -> np.ndarray:
    """Steady surge speed (m/s) at ``frequency`` (Hz), offset 0, for each link length (m)."""
    cases = [Case(f'L{length:.5f}', frequency, dofs=DofSet.HORIZONTAL, link_length=length,
                  actuation=EXPERIMENT_TAIL, formulation=formulation) for length in link_lengths]
    progress = ProgressBar(label) if label else None
    traj = simulate(params, cases, duration, dt, sample_period, progress)
    return np.array([metrics.period_mean(traj.t, traj.x[i, :, 6], frequency, periods)
                     for i in range(len(cases))])


def calibrate_link_length(params: SharkParameters, target: float, frequency: float, duration: float,
                          dt: float, sample_period: float, periods: int, quiet: bool = False,
                          low: float = 0.05, high: float = 0.40, count: int = 12,
                          formulation: FormulationName = FormulationName.EMULATOR,
                          closest: bool = False) -> float:
    """Link length (m) whose cruise speed equals ``target`` (m/s), by two batch sweeps.

    The first sweep brackets the target on [low, high]; the second samples the bracket
    finely and interpolates linearly. With ``closest``, a target above every speed of
    [low, high] gives the length of the fastest cruise instead (the second sweep then
    samples around the first one's fastest and fits a parabola through its top three).

    Raises:
        ValueError: the target speed is outside what [low, high] reaches (and, with
            ``closest``, below it).

    """
    for sweep in range(2):
        lengths = np.linspace(low, high, count)
        label = None if quiet else f'calibration sweep {sweep + 1}/2'
        speeds = cruise_speeds(params, lengths, frequency, duration, dt, sample_period, periods, label, formulation)
        above = np.nonzero(speeds >= target)[0]
        if closest and not above.size and np.all(np.isfinite(speeds)):
            top = int(np.argmax(speeds))
            if sweep == 1 and 0 < top < count - 1:
                return _parabola_top(lengths[top - 1:top + 2], speeds[top - 1:top + 2])
            low, high = float(lengths[max(top - 1, 0)]), float(lengths[min(top + 1, count - 1)])
            continue
        if not above.size or above[0] == 0:
            msg = (f'target {target} m/s outside the speeds {speeds.min():.3f}..{speeds.max():.3f} m/s '
                   f'of link lengths {low:g}..{high:g} m')
            raise ValueError(msg)
        upper = above[0]
        low, high = float(lengths[upper - 1]), float(lengths[upper])
        fine_speeds = speeds[upper - 1:upper + 1]
        if sweep == 1:
            break
    return float(np.interp(target, fine_speeds, [low, high]))


def _parabola_top(x: np.ndarray, y: np.ndarray) -> float:
    """Abscissa of the vertex of the parabola through three points (the middle one highest)."""
    a, b, _ = np.polyfit(x, y, 2)
    return float(-b / (2.0 * a))


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the process exit status."""
    parser = argparse.ArgumentParser(prog='shark-calibrate', description=__doc__.splitlines()[0])
    add_input_arguments(parser)
    parser.add_argument('--target', type=float, default=PAPER_CRUISE_SPEED, help='cruise speed, m/s')
    parser.add_argument('--formulation', choices=[f.value for f in FormulationName],
                        default=FormulationName.EMULATOR.value,
                        help='which formulation to calibrate (default: %(default)s)')
    parser.add_argument('--closest', action='store_true',
                        help='when no link length reaches the target, give the one of the fastest cruise')
    parser.add_argument('--longest', type=float, default=0.40, help='longest link length swept, m')
    args = parser.parse_args(argv)
    formulation = FormulationName(args.formulation)
    inputs = load_inputs(parser.prog, args.params, args.experiments)
    if inputs is None:
        return 2
    params, exp = inputs
    frequency = params.gait.max_frequency
    settings = (frequency, exp.duration, exp.dt, exp.sample_period, exp.average_periods)
    length = calibrate_link_length(params, args.target, *settings, quiet=args.quiet, high=args.longest,
                                   formulation=formulation, closest=args.closest)
    (check,) = cruise_speeds(params, [length], *settings, formulation=formulation)
    current = params.link_length(formulation)
    key = 'formulations.paper_link_length' if formulation is FormulationName.PAPER else 'tail.link_length'
    print(f'{formulation.value}: link length {length:.4f} m gives {check:.4f} m/s at {frequency:g} Hz '
          f'(target {args.target} m/s); config/shark.yaml has {current:.4f} m ({key})')
    print(f'  link_length: {{value: {length:.4f}, unit: m, source: '
          f'"calibrated (shark-calibrate --formulation {formulation.value}) ..."}}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
