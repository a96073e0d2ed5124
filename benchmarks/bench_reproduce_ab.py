"""Two checkouts' ``shark-reproduce`` side by side: wall and CPU seconds of the whole command, runs alternated.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_reproduce_ab.py /tmp/before . --runs 3

Each run is a fresh ``python -m shark_sim.reproduce --quiet --out <tmp>`` importing the
checkout's packages (``src/<pkg>``) with its numba cache warm (one untimed run of each
first). Wall time is what a user waits; CPU time (user + system of the command and its
children, every thread) moves far less with the neighbours' load, and CPU / wall says
how much of the two cores the command kept busy. The order is turned about each run, and
the ratio within each pair, its median and quartiles, is printed beside the medians'
ratio. Also checks that the two checkouts wrote the same metrics.json (but for the run
record) and comparison.md.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ab import checkouts_parser, pythonpath


def reproduce(checkout: Path, out: Path) -> tuple[float, float]:
    """(wall s, CPU s) of one run of ``checkout``'s shark-reproduce writing into ``out``."""
    path = pythonpath(checkout)
    env = {**os.environ, 'PYTHONPATH': path,
           'SHARK_PARAMETERS': str(checkout / 'src' / 'shark_description' / 'config' / 'shark.yaml')}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, '-m', 'shark_sim.reproduce', '--quiet', '--out', str(out)], env=env,
                   cwd=checkout, capture_output=True, timeout=900, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _artefacts(out: Path) -> tuple[object, str]:
    metrics = json.loads((out / 'metrics.json').read_text(encoding='utf-8'))
    metrics.pop('run')
    return metrics, (out / 'comparison.md').read_text(encoding='utf-8')


def main() -> int:
    parser = checkouts_parser(__doc__, 3)
    args = parser.parse_args()
    checkouts = {'before': args.before.resolve(), 'after': args.after.resolve()}
    walls: dict[str, list[float]] = {name: [] for name in checkouts}
    cpus: dict[str, list[float]] = {name: [] for name in checkouts}
    with tempfile.TemporaryDirectory() as tmp:
        outs = {name: Path(tmp) / name for name in checkouts}
        for name, checkout in checkouts.items():
            reproduce(checkout, outs[name])  # fill or load the numba cache
        same = _artefacts(outs['before']) == _artefacts(outs['after'])
        for run in range(args.runs):
            names = list(checkouts) if run % 2 == 0 else list(reversed(checkouts))  # the order turned about
            for name in names:
                wall, cpu = reproduce(checkouts[name], outs[name])
                walls[name].append(wall)
                cpus[name].append(cpu)
                print(f'run {run + 1}/{args.runs} {name}: {wall:.1f} s wall, {cpu:.1f} s CPU', flush=True)
    for name in checkouts:
        print(f'{name:6s} median {statistics.median(walls[name]):.1f} s wall '
              f'({", ".join(f"{v:.1f}" for v in walls[name])}), {statistics.median(cpus[name]):.1f} s CPU '
              f'({", ".join(f"{v:.1f}" for v in cpus[name])})')
    print(f'after / before: wall {statistics.median(walls["after"]) / statistics.median(walls["before"]):.2f}, '
          f'CPU {statistics.median(cpus["after"]) / statistics.median(cpus["before"]):.2f}')
    if args.runs >= 2:  # the ratio within each pair of runs, seconds apart: steadier than the medians' ratio
        for label, values in (('wall', walls), ('CPU', cpus)):
            paired = [a / b for a, b in zip(values['after'], values['before'], strict=True)]
            low, _, high = statistics.quantiles(paired, n=4)
            print(f'paired ratio, {label}: median {statistics.median(paired):.3f} (quartiles {low:.3f}, {high:.3f})')
    print(f'metrics.json and comparison.md {"identical" if same else "DIFFER"}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
