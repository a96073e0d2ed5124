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
cases = [Case(f'c{i}', 0.6 + 0.0005 * i, 0.01 * (i % 20)) for i in range(1000)]
simulate(params, cases[:2], 0.1)


def measure():
    start = time.process_time()
    simulate(params, cases, 1.0)
    return 1000 * 1000 / (time.process_time() - start)
'''


def side(name: str, checkout: Path, flow_terms: bool) -> Side:
    """The batch of ``checkout`` with its own parameter file, the flow terms on or off."""
    parameters = str(checkout / 'src' / 'shark_description' / 'config' / 'shark.yaml')
    env = (('SHARK_PARAMETERS', parameters), ('NUMBA_NUM_THREADS', '1'))
    return Side(name, checkout, f'FLOW_TERMS = {flow_terms}\n' + CHILD, env)


def main() -> int:
    parser = checkouts_parser(__doc__, 10, 'the checkout to compare with it (with formulations)')
    args = parser.parse_args()
    before, after = args.before.resolve(), args.after.resolve()
    sides = [side('before', before, False), side('after', after, False), side('after, flow terms on', after, True)]
    paired_rounds(sides, args.runs, 'case-steps per CPU s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
