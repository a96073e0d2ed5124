"""Two checkouts' batch kernel side by side: case-steps per CPU second, runs alternated.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_batch_ab.py /tmp/before . --runs 3

Each run is a fresh process importing the checkout's packages (``src/<pkg>``) and its
own parameter file, that times ``batch.simulate`` of 1000 gait-driven cases over 2 s
of sim time at 1 kHz in CPU time of that process (every thread), as bench_core_ab.py
does for the simulation core: CPU time moves far less with the neighbours' load than
wall time. The checkout after is also run with the emulator's tail cross flow and
speed-scaled derivatives switched on (docs/turning.md), to price those terms.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
from pathlib import Path

from ab import checkouts_parser, pythonpath

CHILD = '''
import dataclasses
import sys
import time
from shark_description.parameters import load_parameters
from shark_sim.batch import Case, simulate
params = load_parameters()
if sys.argv[1] == 'on':
    emulator = dataclasses.replace(params.formulations.emulator, tail_cross_flow=True, speed_scaled_derivatives=True)
    params = dataclasses.replace(params, formulations=dataclasses.replace(params.formulations, emulator=emulator))
cases = [Case(f'c{i}', 0.6 + 0.0005 * i, 0.01 * (i % 20)) for i in range(1000)]
simulate(params, cases[:2], 0.1)
start = time.process_time()
simulate(params, cases, 2.0)
print(1000 * 2000 / (time.process_time() - start))
'''


def throughput(checkout: Path, terms: str) -> float:
    """Case-steps per CPU second of one run of ``checkout``'s batch (``terms`` 'on' switches the flow terms on)."""
    path = pythonpath(checkout)
    env = {**os.environ, 'PYTHONPATH': path,
           'SHARK_PARAMETERS': str(checkout / 'src' / 'shark_description' / 'config' / 'shark.yaml')}
    done = subprocess.run([sys.executable, '-c', CHILD, terms], env=env, cwd=checkout, capture_output=True,
                          text=True, timeout=900, check=True)
    return float(done.stdout.split()[-1])


def main() -> int:
    parser = checkouts_parser(__doc__, 3, 'the checkout to compare with it (with formulations)')
    args = parser.parse_args()
    runs = {'before': (args.before, 'off'), 'after': (args.after, 'off'), 'after, flow terms on': (args.after, 'on')}
    results: dict[str, list[float]] = {name: [] for name in runs}
    for run in range(args.runs):
        for name, (checkout, terms) in runs.items():
            results[name].append(throughput(checkout.resolve(), terms))
            print(f'run {run + 1}/{args.runs} {name}: {results[name][-1]:.3g} case-steps per CPU s', flush=True)
    base = statistics.median(results['before'])
    for name, values in results.items():
        median = statistics.median(values)
        print(f'{name:22s} median {median:.3g} case-steps per CPU s ({", ".join(f"{v:.3g}" for v in values)}), '
              f'{median / base:.2f} x before')
    return 0


if __name__ == '__main__':
    sys.exit(main())
