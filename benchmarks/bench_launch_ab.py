"""The main job (or a survey) through shark-launch, two checkouts in alternated runs.

    CYCLONEDDS_URI=file://$PWD/src/shark_sim/config/cyclonedds_loopback.xml ROS_DOMAIN_ID=131 \\
        .venv/bin/python benchmarks/bench_launch_ab.py BEFORE AFTER [--what mission|survey] [--runs 3] \\
        [--before-flag FLAG] [--after-flag FLAG]

Each run is ``python -m shark_sim.launcher --<what> --free-run --record DIR`` (and the
side's ``--before-flag``/``--after-flag`` flags, such as ``--one-process``, so that one
checkout can be compared with itself) with the
checkout's packages first on PYTHONPATH, so each uses its own code and its own numba
cache (one warm-up run of each first, not counted, fills the caches). Per run: the
wall time in all and from sim_node's "stepping" line (lockstep engaged) to the end,
and the CPU time of the whole graph (every node the launcher reaped, from
``RUSAGE_CHILDREN``), s. Medians at the end; issue 9's goal is 5 s after start-up.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ab import checkouts_parser, pythonpath

STEPPING = 'lockstep: every input has a publisher; stepping'


def one_run(checkout: Path, what: str, flags: list[str]) -> tuple[float, float, float]:
    """Wall time in all, wall time after lockstep engaged, and the graph's CPU time, s, of one run."""
    with tempfile.TemporaryDirectory() as scratch:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.monotonic()
        stepping = None
        launcher = subprocess.Popen(
            [sys.executable, '-m', 'shark_sim.launcher', f'--{what}', '--free-run', '--record',
             str(Path(scratch) / 'bag'), '--timeout', '300', *flags],
            env={**os.environ, 'PYTHONPATH': pythonpath(checkout)}, cwd=checkout, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True)
        assert launcher.stdout is not None
        lines = []
        for line in launcher.stdout:
            lines.append(line)
            if stepping is None and STEPPING in line:
                stepping = time.monotonic()
        code = launcher.wait(60)
        end = time.monotonic()
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if code != 0 or stepping is None:
        sys.stdout.write(''.join(lines[-30:]))
        msg = f'{checkout}: shark-launch --{what} exited {code}' + ('' if stepping else ', never stepping')
        raise RuntimeError(msg)
    cpu = (after.ru_utime - usage.ru_utime) + (after.ru_stime - usage.ru_stime)
    return end - start, end - stepping, cpu


def main() -> int:
    parser = checkouts_parser(__doc__, 3)
    parser.add_argument('--what', choices=('mission', 'survey'), default='mission', help='the graph to run')
    parser.add_argument('--before-flag', action='append', default=[], help="a launcher flag of BEFORE's runs")
    parser.add_argument('--after-flag', action='append', default=[], help="a launcher flag of AFTER's runs")
    args = parser.parse_args()
    checkouts = {'before': args.before.resolve(), 'after': args.after.resolve()}
    flags = {'before': args.before_flag, 'after': args.after_flag}
    for name, checkout in checkouts.items():
        wall, _, _ = one_run(checkout, args.what, flags[name])
        print(f'warm-up {name}: {wall:.1f} s', flush=True)
    results: dict[str, list[tuple[float, float, float]]] = {name: [] for name in checkouts}
    for run in range(args.runs):
        for name, checkout in checkouts.items():
            results[name].append(one_run(checkout, args.what, flags[name]))
            wall, after_start, cpu = results[name][-1]
            print(f'run {run + 1}/{args.runs} {name}: {wall:.1f} s in all, {after_start:.1f} s after lockstep '
                  f'engaged, {cpu:.1f} CPU s', flush=True)
    for name, values in results.items():
        wall, after_start, cpu = (statistics.median(v[i] for v in values) for i in range(3))
        print(f'{name:6s} median {wall:.1f} s in all, {after_start:.1f} s after lockstep engaged, {cpu:.1f} CPU s')
    # Each run of after against the run of before beside it: the load changes less within a pair than over the set.
    ratios = [[a[i] / b[i] for b, a in zip(results['before'], results['after'], strict=True)] for i in range(3)]
    wall, after_start, cpu = (statistics.median(r) for r in ratios)
    print(f'after / before, median of the runs in pairs: {wall:.3f} in all, {after_start:.3f} after lockstep, '
          f'{cpu:.3f} CPU')
    return 0


if __name__ == '__main__':
    sys.exit(main())
