"""Batch throughput of the dynamics core, next to a naive per-case loop of the same model.

    .venv/bin/python benchmarks/bench_batch.py [--repeat 3] [--no-reproduce] [--json FILE]

Reports case-steps per second (one case advanced by one 1 ms RK4 step, gait law
included) for N = 1, 100, 1000, 10000 vehicles (as ``batch.simulate`` steps them: whole
blocks of lanes.LANES alike cases at once, the rest one by one, so N = 1 is the one-by-one
kernel and the larger batches mostly the lanes), the naive baseline (the very same
source interpreted by CPython: a child process with NUMBA_DISABLE_JIT=1 loops over
cases and steps), their ratio to it and to N = 1, the single vehicle as a real-time
factor at 1 kHz (one call a step, ``Vehicle.step``, and the simulator's compiled chunk,
``Vehicle.advance``), and shark-reproduce's wall time
(with a warm numba cache) beside its start-up: the first batch call of a fresh
process, with an empty cache (compiling) and with the cache filled. Each figure
is measured ``--repeat`` times and the median printed; every figure comes from this
one run, and the machine is noisy, so compare ratios, not absolute numbers across runs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

# The naive child is started with NUMBA_DISABLE_JIT=1 in its environment, so these
# imports give it the same functions as plain Python.
from shark_control import gait
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.batch import _advance_all, _lane_blocks
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import DofSet, Vehicle, pack

DT = 1e-3
SIZES = (1, 100, 1000, 10000)
_NAIVE_CHILD = '--naive-child'


def _inputs(n: int) -> dict[str, np.ndarray]:
    params = load_parameters()
    rng = np.random.default_rng(1)
    return {
        'states': np.zeros((n, 12)),
        'gait_states': np.zeros((n, gait.N_GAIT_STATE)),
        'servos': np.zeros((n, 5, 5)),
        'kinematics': np.zeros((n, dyn.N_KIN)),
        'prm': np.tile(pack(params), (n, 1)),
        'commands': np.column_stack([rng.uniform(0.2, 1.2, n), rng.uniform(-0.2, 0.2, n), np.ones(n)]),
        'law': gait.law_vector(params.gait, params.joint_servo),
        'fins': np.full((n, 2), 0.1),
        'x_w': np.zeros(n),
        'mask': np.tile(DofSet.FULL.mask, (n, 1)),
        'servo_limits': np.zeros((5, 3)),
        'frame': np.zeros(n, dtype=np.int64),  # kinematic joints: the paper's model
        'timed': np.zeros(n, dtype=np.uint8),  # held over each step (1 ms); nonzero: at the RK4 stages' times
    }


def batch_rate(n: int, budget_s: float = 2.0, timed: bool = False) -> float:
    """Case-steps/s of the compiled, threaded batch runner for ``n`` vehicles (best call within the budget).

    ``timed``: the kinematic tail at the RK4 stages' times (Actuation.KINEMATIC_STAGES), as the
    reproduction runs it, instead of held over each step.
    """
    a = _inputs(n)
    a['timed'][:] = timed
    samples = np.empty((n, 2, 12))
    blocks, singles = _lane_blocks(a['prm'], a['timed'])
    args = (blocks, singles, a['states'], a['gait_states'], a['servos'], a['kinematics'], a['prm'], a['commands'],
            a['law'], a['fins'], a['x_w'], a['mask'], a['servo_limits'], a['frame'], a['timed'], 0, DT)
    _advance_all(*args, 10, samples, 1, 2)  # compile or load, warm up
    steps = max(10, int(2e5 / n))
    best = 0.0
    deadline = time.perf_counter() + budget_s
    while True:
        start = time.perf_counter()
        _advance_all(*args, steps, samples, 1, 2)
        elapsed = time.perf_counter() - start
        best = max(best, n * steps / elapsed)
        if time.perf_counter() > deadline:
            return best


def single_step_rate(budget_s: float = 2.0) -> float:
    """Steps/s of Vehicle.step, the simulator node's per-tick call."""
    vehicle = Vehicle(load_parameters())
    kin = np.radians([2.0, -8.0, 12.0, 30.0, 60.0, 90.0, -100.0, -200.0, -300.0])
    fins = np.full(2, 0.1)
    vehicle.step(kin, fins, 0.0, DT)
    best = 0.0
    deadline = time.perf_counter() + budget_s
    while time.perf_counter() < deadline:
        start = time.perf_counter()
        for _ in range(5000):
            vehicle.step(kin, fins, 0.0, DT)
        best = max(best, 5000 / (time.perf_counter() - start))
    return best


def chunk_rate(seconds: float = 20.0) -> float:
    """Steps/s of Vehicle.advance, the simulator's compiled chunk (servo bank and RK4), as bench_graph.py's bare
    model: a fresh vehicle, tail setpoints once, ``seconds`` of sim time in one call."""
    params = load_parameters()
    state = np.zeros(dyn.N_STATE)
    state[2] = 5.0
    vehicle = Vehicle(params, state=state)
    lim = servo.bank_limits(params)
    bank = servo.with_setpoint(servo.at_rest(servo.N_BANK), servo.TAIL, np.array([0.3, 0.4, 0.5]),
                               np.array([1.0, 1.0, 1.0]))
    Vehicle(params, state=state).advance(bank.copy(), lim, 0.0, DT, 10)  # compile, or load the cache
    steps = round(seconds / DT)
    start = time.perf_counter()
    vehicle.advance(bank, lim, 0.0, DT, steps)
    return steps / (time.perf_counter() - start)


def naive_rate_in_child(cases: int = 20, steps: int = 50) -> float:
    """Case-steps/s of a plain Python loop over cases, in a child without numba's JIT."""
    env = {**os.environ, 'NUMBA_DISABLE_JIT': '1'}
    done = subprocess.run([sys.executable, __file__, _NAIVE_CHILD, str(cases), str(steps)], env=env,
                          capture_output=True, text=True, timeout=600, check=True)
    return float(done.stdout.strip())


def _naive_loop(cases: int, steps: int) -> float:
    a = _inputs(cases)
    start = time.perf_counter()
    for i in range(cases):
        x, g = a['states'][i], a['gait_states'][i]
        for _ in range(steps):
            g, kin = gait.gait_update(g, a['commands'][i], a['law'], DT)
            x = dyn.rk4_step(x, a['prm'][i], kin, a['fins'][i], a['x_w'][i], a['mask'][i], DT)
    return cases * steps / (time.perf_counter() - start)


_START_UP = ('import time; t = time.perf_counter()\n'
             'from shark_description.parameters import load_parameters\n'
             'from shark_sim.batch import Case, simulate\n'
             'simulate(load_parameters(), [Case("a", 1.0)], 0.02)\n'
             'print(time.perf_counter() - t)')


def start_up_s(cache_dir: str | None) -> float:
    """Seconds from a fresh interpreter to its first batch result: imports plus numba compiling or loading."""
    env = dict(os.environ)
    if cache_dir is not None:
        env['NUMBA_CACHE_DIR'] = cache_dir
    done = subprocess.run([sys.executable, '-c', _START_UP], env=env, capture_output=True, text=True,
                          timeout=600, check=True)
    return float(done.stdout.strip())


def reproduce_wall_s() -> float:
    """Wall seconds of the whole shark-reproduce command (all cases, metrics, figures), warm cache."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, '-m', 'shark_sim.reproduce', '--quiet', '--out', out],
                       capture_output=True, timeout=600, check=True)
        return time.perf_counter() - start


def median_of(repeat: int, measure: Callable[[], float]) -> tuple[float, list[float]]:
    """The median of ``repeat`` measurements, and all of them."""
    values = [measure() for _ in range(repeat)]
    return statistics.median(values), values


def main() -> int:
    if len(sys.argv) == 4 and sys.argv[1] == _NAIVE_CHILD:
        print(_naive_loop(int(sys.argv[2]), int(sys.argv[3])))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--json', type=Path, help='also write the figures here')
    parser.add_argument('--repeat', type=int, default=3, help='measurements per figure; the median is printed')
    parser.add_argument('--no-reproduce', action='store_true', help='skip the shark-reproduce timings')
    args = parser.parse_args()

    naive, naive_all = median_of(args.repeat, naive_rate_in_child)
    rows: list[dict[str, object]] = []
    for n in SIZES:
        rate, rate_all = median_of(args.repeat, lambda n=n: batch_rate(n))
        rows.append({'n': n, 'case_steps_per_s': rate, 'runs': rate_all})
    timed, timed_all = median_of(args.repeat, lambda: batch_rate(1000, timed=True))
    single, single_all = median_of(args.repeat, single_step_rate)
    chunk, chunk_all = median_of(args.repeat, chunk_rate)
    one = float(rows[0]['case_steps_per_s'])  # type: ignore[arg-type]
    print(f'medians of {args.repeat} runs each')
    print(f'naive per-case Python loop (same source, no JIT): {naive:12.4g} case-steps/s')
    print(f'{"N":>6} {"case-steps/s":>14} {"x naive":>10} {"x N=1":>8}')
    for row in rows:
        rate = float(row['case_steps_per_s'])  # type: ignore[arg-type]
        row['speedup_vs_naive'] = rate / naive
        row['speedup_vs_n1'] = rate / one
        print(f'{row["n"]:>6} {rate:>14.4g} {rate / naive:>10.0f} {rate / one:>8.2f}')
    print(f'N = 1000, the tail at the RK4 stages\' times (the reproduction\'s): {timed:.4g} case-steps/s '
          f'({timed / rows[2]["case_steps_per_s"]:.2f} x held; at the reproduction\'s 5 ms steps '
          f'{timed * 5e-3:.4g} case-seconds/s against {float(rows[2]["case_steps_per_s"]) * 1e-3:.4g} held at 1 ms)')
    print(f'single-vehicle step, one call a step (Vehicle.step): {single:.4g} steps/s = '
          f'{single / 1000:.0f}x real time at 1 kHz')
    print(f'single vehicle, compiled chunk (Vehicle.advance): {chunk:.4g} steps/s = '
          f'{chunk / 1000:.0f}x real time at 1 kHz')
    figures: dict[str, object] = {'repeat': args.repeat, 'naive_case_steps_per_s': naive, 'naive_runs': naive_all,
                                  'batch': rows, 'timed_n1000_case_steps_per_s': timed, 'timed_runs': timed_all,
                                  'single_steps_per_s': single, 'single_runs': single_all,
                                  'single_real_time_factor_1khz': single / 1000, 'chunk_steps_per_s': chunk,
                                  'chunk_runs': chunk_all, 'chunk_real_time_factor_1khz': chunk / 1000}
    if not args.no_reproduce:
        def cold() -> float:
            with tempfile.TemporaryDirectory() as cache:
                return start_up_s(cache)
        compile_s, compile_all = median_of(args.repeat, cold)
        start_up_s(None)  # fill the package's own cache, so the next figures are warm
        warm_s, warm_all = median_of(args.repeat, lambda: start_up_s(None))
        wall_s, wall_all = median_of(args.repeat, reproduce_wall_s)
        print(f'start-up to the first batch result: {compile_s:.2f} s compiling (empty cache), '
              f'{warm_s:.2f} s from the cache')
        print(f'shark-reproduce, whole command, warm cache: {wall_s:.2f} s wall')
        figures.update({'start_up_compile_s': compile_s, 'start_up_compile_runs': compile_all,
                        'start_up_cached_s': warm_s, 'start_up_cached_runs': warm_all,
                        'reproduce_wall_s': wall_s, 'reproduce_wall_runs': wall_all})
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
