"""Two checkouts' batch kernel side by side: case-steps per CPU second, in paired rounds.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_batch_ab.py /tmp/before . --runs 10

One worker process per side imports the checkout's packages (``src/<pkg>``) and its own
parameter file and compiles or loads the kernel; then each round times ``batch.simulate``
of 1000 gait-driven cases over 1 s of sim time at 1 kHz in each worker in turn, on one
numba thread, in CPU time of that process, as bench_core_ab.py does for the simulation
core: CPU time moves far less with the neighbours' load than wall time, the paired ratio
(``ab.paired_rounds``) compares measurements seconds apart, and one thread times the
kernel's own work without OpenMP's threads spinning at the end of each compiled call
(bench_batch.py gives the two-core throughput). The checkout after is also
run with the emulator's tail cross flow and speed-scaled derivatives switched on
(docs/turning.md), to price those terms.

``--reproduction`` times shark-reproduce's own batch instead: its cases in both
formulations (surge-sway-yaw, roll and pitch frozen, and 6-DOF) over 2 s of sim time at
each checkout's own experiment step, in case-seconds (cases times sim seconds) per CPU s.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ab import Side, checkouts_parser, paired_rounds

CHILD = '''
import dataclasses
import time
from shark_description.parameters import load_parameters
from shark_sim.batch import Case, simulate
params = load_parameters()
if FLOW_TERMS:
    emulator = dataclasses.replace(params.formulations.emulator, tail_cross_flow=True, speed_scaled_derivatives=True)
    params = dataclasses.replace(params, formulations=dataclasses.replace(params.formulations, emulator=emulator))
if REPRODUCTION:
    from shark_sim import reproduce
    experiments = reproduce.load_experiments(reproduce.default_experiment_file(), params)
    trim = reproduce.zero_lift_fin_angle(params)
    cases = [case for f in reproduce.FORMULATIONS
             for case in reproduce.build_cases(experiments, f, params.formulations.get(f).six_dof, trim)]
    seconds, dt, per = 2.0, experiments.dt, 1.0  # case-seconds
else:
    cases = [Case(f'c{i}', 0.6 + 0.0005 * i, 0.01 * (i % 20)) for i in range(1000)]
    seconds, dt, per = 1.0, 1e-3, 1e-3  # case-steps
simulate(params, cases[:2], 0.1, dt)


def measure():
    start = time.process_time()
    simulate(params, cases, seconds, dt)
    return len(cases) * seconds / per / (time.process_time() - start)
'''


def side(name: str, checkout: Path, flow_terms: bool, reproduction: bool) -> Side:
    """The batch of ``checkout`` with its own parameter file, the flow terms on or off, on either mix of cases."""
    parameters = str(checkout / 'src' / 'shark_description' / 'config' / 'shark.yaml')
    env = (('SHARK_PARAMETERS', parameters), ('NUMBA_NUM_THREADS', '1'))
    return Side(name, checkout, f'FLOW_TERMS = {flow_terms}\nREPRODUCTION = {reproduction}\n' + CHILD, env)


def main() -> int:
    parser = checkouts_parser(__doc__, 10, 'the checkout to compare with it (with formulations)')
    parser.add_argument('--reproduction', action='store_true', help="shark-reproduce's cases instead of 1000 alike")
    args = parser.parse_args()
    before, after = args.before.resolve(), args.after.resolve()
    mix = args.reproduction
    sides = [side('before', before, False, mix), side('after', after, False, mix)]
    if not mix:  # the reproduction runs each formulation as its parameter set has it
        sides.append(side('after, flow terms on', after, True, mix))
    paired_rounds(sides, args.runs, 'case-seconds per CPU s' if mix else 'case-steps per CPU s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
