"""Two checkouts' simulation core side by side: sim seconds per CPU second, runs alternated.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_core_ab.py /tmp/before . --runs 5
    .venv/bin/python benchmarks/bench_core_ab.py /tmp/before . --runs 5 --bare

With ``--bare`` each run times the bare model instead, the single vehicle's compiled
chunk (``Vehicle.advance``: servo bank and RK4, 100 sim seconds in one call, as
bench_graph.py's bare-model factor), whose sim seconds per CPU second are its
real-time factor at 1 kHz.

Each run is a fresh process that imports the checkout's packages (``src/<pkg>``),
builds :class:`shark_sim.simulation.Simulation` (compiling or loading its kernels),
then times 20 sim seconds of ``advance`` at 1 kHz with a beating tail and no
transport, in CPU time of that process: on a shared machine CPU time moves far less
with the neighbours' load than wall time does, and alternating the two checkouts
exposes both to the same load. Needs checkouts from the sim_node split (9a12704) on.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
from pathlib import Path

from ab import checkouts_parser, pythonpath

CHILD = '''
import time
import numpy as np
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.simulation import Simulation, SimulationConfig
sim = Simulation(load_parameters(), SimulationConfig(initial_depth=5.0), lambda topic, payload: None)
sim.set_setpoint(servo.TAIL, np.array([0.3, 0.4, 0.5]), np.array([1.0, 1.0, 1.0]))
sim.advance(1000)
start = time.process_time()
sim.advance(20000)
print(20.0 / (time.process_time() - start))
'''

BARE_CHILD = '''
import time
import numpy as np
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.model.vehicle import Vehicle
params = load_parameters()
state = np.zeros(12)
state[2] = 5.0
vehicle = Vehicle(params, state=state)
lim = servo.bank_limits(params)
bank = servo.with_setpoint(servo.at_rest(servo.N_BANK), servo.TAIL, np.array([0.3, 0.4, 0.5]),
                          np.array([1.0, 1.0, 1.0]))
vehicle.advance(bank, lim, 0.0, 1e-3, 10)
start = time.process_time()
vehicle.advance(bank, lim, 0.0, 1e-3, 100000)
print(100.0 / (time.process_time() - start))
'''


def core_factor(checkout: Path, child: str = CHILD) -> float:
    """Sim seconds per CPU second of one run of ``checkout``'s simulation core (or of ``child``'s code)."""
    path = pythonpath(checkout)
    done = subprocess.run([sys.executable, '-c', child], env={**os.environ, 'PYTHONPATH': path}, cwd=checkout,
                          capture_output=True, text=True, timeout=600, check=True)
    return float(done.stdout.split()[-1])


def main() -> int:
    parser = checkouts_parser(__doc__, 5)
    parser.add_argument('--bare', action='store_true', help='time the bare model (Vehicle.advance) instead')
    args = parser.parse_args()
    child = BARE_CHILD if args.bare else CHILD
    results: dict[str, list[float]] = {'before': [], 'after': []}
    for run in range(args.runs):
        for name, values in results.items():
            values.append(core_factor(getattr(args, name).resolve(), child))
            print(f'run {run + 1}/{args.runs} {name}: {values[-1]:.1f} sim s per CPU s', flush=True)
    for name, values in results.items():
        runs = ', '.join(f'{v:.0f}' for v in values)
        print(f'{name:6s} median {statistics.median(values):.1f} sim s per CPU s ({runs})')
    print(f'after / before: {statistics.median(results["after"]) / statistics.median(results["before"]):.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
