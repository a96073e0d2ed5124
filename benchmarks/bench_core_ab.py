"""Two checkouts' simulation core side by side: sim seconds per CPU second, in paired rounds.

    git worktree add /tmp/before <rev>
    .venv/bin/python benchmarks/bench_core_ab.py /tmp/before . --runs 10
    .venv/bin/python benchmarks/bench_core_ab.py /tmp/before . --runs 10 --reef
    .venv/bin/python benchmarks/bench_core_ab.py /tmp/before . --runs 10 --bare

One worker process per side imports the checkout's packages (``src/<pkg>``) and builds
:class:`shark_sim.simulation.Simulation` (compiling or loading its kernels); each round
then times 10 sim seconds of ``advance`` at 1 kHz with a beating tail and no transport in
each worker in turn, in CPU time of that process: on a shared machine CPU time moves far
less with the neighbours' load than wall time does, and the paired ratio
(``ab.paired_rounds``) compares measurements seconds apart. The seabed is flat, 15 m under
the start, unless ``--reef`` puts it on the default reef, as sim_node has it (its echo
sounder then ranges a height map, ten times a second). With ``--bare`` each round
times the bare model instead, the single vehicle's compiled chunk (``Vehicle.advance``:
servo bank and RK4, 50 sim seconds in one call, as bench_graph.py's bare-model factor),
whose sim seconds per CPU second are its real-time factor at 1 kHz. Needs checkouts from
the sim_node split (9a12704) on.
"""

from __future__ import annotations

import sys

from ab import Side, checkouts_parser, paired_rounds

CHILD = '''
import time
import numpy as np
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.simulation import Simulation, SimulationConfig
from shark_sim.terrain import TerrainSpec
terrain = TerrainSpec.from_parameter('reef') if REEF else None
sim = Simulation(load_parameters(), SimulationConfig(initial_depth=5.0, terrain=terrain), lambda topic, payload: None)
sim.set_setpoint(servo.TAIL, np.array([0.3, 0.4, 0.5]), np.array([1.0, 1.0, 1.0]))
sim.advance(1000)


def measure():
    start = time.process_time()
    sim.advance(10000)
    return 10.0 / (time.process_time() - start)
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


def measure():
    start = time.process_time()
    vehicle.advance(bank, lim, 0.0, 1e-3, 50000)
    return 50.0 / (time.process_time() - start)
'''


def main() -> int:
    parser = checkouts_parser(__doc__, 10)
    parser.add_argument('--bare', action='store_true', help='time the bare model (Vehicle.advance) instead')
    parser.add_argument('--reef', action='store_true', help='the simulation over the default reef, not flat')
    args = parser.parse_args()
    child = BARE_CHILD if args.bare else f'REEF = {args.reef}\n' + CHILD
    sides = [Side('before', args.before.resolve(), child), Side('after', args.after.resolve(), child)]
    paired_rounds(sides, args.runs, 'sim s per CPU s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
