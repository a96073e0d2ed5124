"""Batch sweeps on Dask distributed next to the in-process batch, and what Dask costs shark-reproduce.

    .venv/bin/python benchmarks/bench_dask.py [--cases 10000] [--duration 2] [--workers 2] [--repeat 3]
        [--no-reproduce] [--json FILE]

Runs shark-sweep's batch metrics (the graph's actuation: gait setpoints per servo
frame, servo model, full 6-DOF) of ``--cases`` cases of ``--duration`` s each, once
in this process (the compiled kernel's threads over the cases, in chunks of 1000
for the memory) and once on a local Dask cluster of ``--workers`` single-threaded
worker processes (chunks of 500 cases a task), checks that both give the same
metrics, and prints case-steps per second of each (a case-step: one case advanced
one 1 ms RK4 step), the cluster's start-up, and shark-reproduce's wall time with
and without ``--dask`` (warm numba cache). Medians of ``--repeat`` runs; the machine
is shared and noisy, so compare the ratios of one run.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shark_bag.sweep import batch_metrics, sweep_metrics_on
from shark_description.parameters import load_parameters
from shark_sim import distributed
from shark_sim.batch import Actuation

DT = 1e-3


def _cases(count: int) -> list[tuple[float, float, float]]:
    """``count`` (frequency, offset, fin) cases: the first ``count`` of a cubic grid over the gait's range."""
    side = math.ceil(count ** (1 / 3) - 1e-9)
    grid = itertools.product(np.linspace(0.6, 1.2, side), np.radians(np.linspace(-12.0, 12.0, side)),
                             np.radians(np.linspace(-20.0, 20.0, side)))
    return [(float(f), float(o), float(a)) for f, o, a in itertools.islice(grid, count)]


def _reproduce(*extra: str) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.monotonic()
        subprocess.run([sys.executable, '-m', 'shark_sim.reproduce', '--quiet', '--out', out, *extra], check=True,
                       capture_output=True)
        return time.monotonic() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--cases', type=int, default=10_000)
    parser.add_argument('--duration', type=float, default=2.0, help='sim seconds per case')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--no-reproduce', action='store_true')
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args()
    params = load_parameters()
    cases = _cases(args.cases)
    settle = 0.0
    steps = len(cases) * round(args.duration / DT)
    batch_metrics(params, cases[:2], args.duration, settle, Actuation.SERVO)  # compile (or load) first

    def in_process() -> list[dict[str, float]]:
        return [row for part in distributed.chunks(cases, 1000)
                for row in batch_metrics(params, part, args.duration, settle, Actuation.SERVO)]

    here_times, dask_times, startups = [], [], []
    reference = None
    for _ in range(args.repeat):
        start = time.monotonic()
        reference = in_process()
        here_times.append(time.monotonic() - start)
        start = time.monotonic()
        with distributed.client(workers=args.workers) as dask:
            startups.append(time.monotonic() - start)
            # A first small map loads the kernels from the cache on every worker, outside the timing.
            sweep_metrics_on(dask, params, cases[:2 * args.workers], args.duration, settle,
                                         Actuation.SERVO, chunk=1)
            start = time.monotonic()
            on_dask = sweep_metrics_on(dask, params, cases, args.duration, settle, Actuation.SERVO,
                                                   chunk=500)
            dask_times.append(time.monotonic() - start)
        if on_dask != reference:
            print('bench_dask: Dask and in-process metrics differ', file=sys.stderr)
            return 1
    here, there = statistics.median(here_times), statistics.median(dask_times)
    result = {
        'cases': len(cases), 'duration_s': args.duration, 'case_steps': steps, 'workers': args.workers,
        'in_process_s': here_times, 'dask_s': dask_times, 'dask_startup_s': startups,
        'in_process_case_steps_per_s': steps / here, 'dask_case_steps_per_s': steps / there,
        'dask_over_in_process': here / there, 'identical': True,
    }
    print(f'{len(cases)} cases x {args.duration:g} s ({steps:.3g} case-steps), servo actuation, full 6-DOF')
    print(f'  in process:        {steps / here:.3g} case-steps/s ({here:.1f} s; runs '
          f'{", ".join(f"{t:.1f}" for t in here_times)})')
    print(f'  Dask, {args.workers} workers:   {steps / there:.3g} case-steps/s ({there:.1f} s; runs '
          f'{", ".join(f"{t:.1f}" for t in dask_times)}), x{here / there:.2f} in-process; cluster start-up '
          f'{statistics.median(startups):.1f} s')
    print('  metrics identical: yes')
    if not args.no_reproduce:
        _reproduce()  # fill the cache
        plain = statistics.median(_reproduce() for _ in range(args.repeat))
        with_dask = statistics.median(_reproduce('--dask', '--workers', str(args.workers)) for _ in range(args.repeat))
        result.update({'reproduce_s': plain, 'reproduce_dask_s': with_dask})
        print(f'  shark-reproduce: {plain:.1f} s in process, {with_dask:.1f} s with --dask ({args.workers} workers)')
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2), encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main())
