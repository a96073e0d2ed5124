"""Do two checkouts' simulators publish the same bytes? The check beside a speed change that must not change them.

    git worktree add --detach /tmp/before <rev>
    .venv/bin/python benchmarks/outputs_ab.py /tmp/before .
    .venv/bin/python benchmarks/outputs_ab.py /tmp/before . --batch

Each checkout runs, in a fresh process importing its packages (``src/<pkg>``), three
swimming runs of :class:`shark_sim.simulation.Simulation` with no transport: 30 s over a
flat seabed, 30 s and 20 s over the default reef (the second near enough to touch it), the
tail and fins set every third chunk, the weight moved and stopped, in chunks of 1 to 33
steps. Each run's digest is the sha256 of every message's topic and CDR bytes in emit
order, every notice, and the final state. Prints the digests side by side; exits 1 if
any differ. Both checkouts need ``Simulation`` with its ``notify`` and ``set_weight(moving=)`` (becccd0 has them).

``--batch`` compares the batch instead (``shark_sim.batch``): ``simulate`` of 122 cases over
3 s (every actuation, DOF set and formulation, with weights, link lengths and depths varied,
and groups of alike cases large enough for the lanes), 30 of them again with the tail's flow
terms on, and ``simulate_legs`` through a schedule; each digest is the sha256 of the sampled
states.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from ab import pythonpath

CHILD = '''
import hashlib
import math
import numpy as np
from shark_description.parameters import load_parameters
from shark_sim import servo
from shark_sim.simulation import Simulation, SimulationConfig
from shark_sim.terrain import TerrainSpec


def digest(config, seconds, chunks):
    h = hashlib.sha256()
    count = 0

    def emit(topic, payload):
        nonlocal count
        h.update(str(topic).encode())
        h.update(bytes(payload))
        count += 1

    sim = Simulation(load_parameters(), config, emit, notify=lambda text: h.update(text.encode()))
    chunk = 0
    while sim.steps < seconds * 1000:
        t = sim.steps * 1e-3
        if chunk % 3 == 0:
            phase = 2 * math.pi * 1.5 * t
            sim.set_setpoint(servo.TAIL, np.array([0.4 * math.sin(phase + i) for i in range(3)]),
                             np.array([0.4 * 3 * math.pi * math.cos(phase + i) for i in range(3)]))
            sim.set_setpoint(servo.FINS, np.array([0.3, 0.3]) * math.sin(t), np.zeros(2))
        if chunk % 5 == 0:
            sim.set_weight(0.01 * math.sin(0.5 * t), moving=chunk % 10 == 0)
        sim.advance(chunks[chunk % len(chunks)])
        chunk += 1
    h.update(np.asarray(sim.state).tobytes())
    return count, h.hexdigest()


for name, config, seconds, chunks in (
        ('flat, 30 s', SimulationConfig(seed=3, initial_depth=3.0), 30, (7, 33)),
        ('reef, 30 s', SimulationConfig(seed=4, initial_depth=9.0, terrain=TerrainSpec()), 30, (20, 13, 1)),
        ('reef, near the bottom, 20 s', SimulationConfig(seed=5, initial_depth=11.5, terrain=TerrainSpec()), 20,
         (10,))):
    count, value = digest(config, seconds, chunks)
    print(f'{name}|{count}|{value}')
'''


BATCH_CHILD = '''
import dataclasses
import hashlib
import math
from shark_description.parameters import FormulationName, load_parameters
from shark_sim.batch import Actuation, Case, Leg, simulate, simulate_legs
from shark_sim.model.vehicle import DofSet

params = load_parameters()
cases = [Case(f'{act.value}-{dofs.name}-{form.value}-{k}', 0.5 + 0.3 * k, math.radians(3 * k - 2),
              math.radians(10 - 7 * k), dofs, weight_position=0.01 * (k - 1), actuation=act, formulation=form,
              link_length=None if k < 2 else 0.16, initial_depth=3.0 + k)
         for act in Actuation for dofs in DofSet for form in FormulationName
         for k in range(3 if act is Actuation.KINEMATIC else 2)]
cases += [Case(f'many{i}', 0.6 + 0.001 * i, 0.01 * (i % 9), 0.05, DofSet.FULL) for i in range(40)]
cases += [Case(f'stages{i}', 0.7 + 0.001 * i, 0.01 * (i % 7), -0.05, DofSet.FULL,
               actuation=Actuation.KINEMATIC_STAGES) for i in range(20)]
cases += [Case(f'servo{i}', 0.9 + 0.001 * i, 0.02 * (i % 5), 0.1, DofSet.FROZEN_ROLL_PITCH,
               actuation=Actuation.SERVO) for i in range(20)]
flow = dataclasses.replace(params.formulations.emulator, tail_cross_flow=True, speed_scaled_derivatives=True)
with_flow = dataclasses.replace(params, formulations=dataclasses.replace(params.formulations, emulator=flow))
for name, traj in ((f'simulate, {len(cases)} cases, 3 s', simulate(params, cases, 3.0)),
                   ('simulate, 30 cases, the tail flow terms on, 2 s', simulate(with_flow, cases[:30], 2.0)),
                   ('simulate_legs, 1.5 s', simulate_legs(params, [Leg(0.5, enable=False),
                                                                   Leg(1.0, 1.0, 0.1, 0.1, 0.01)], 2.0))):
    print(f'{name}|{traj.x.shape[0]}|{hashlib.sha256(traj.x.tobytes()).hexdigest()}')
'''


def digests(checkout: Path, child: str) -> list[tuple[str, str, str]]:
    """(run, messages or runs, sha256) of each run of ``child`` in ``checkout``."""
    path = pythonpath(checkout)
    done = subprocess.run([sys.executable, '-c', child], env={**os.environ, 'PYTHONPATH': path}, cwd=checkout,
                          capture_output=True, text=True, timeout=600, check=True)
    rows = [line.split('|') for line in done.stdout.splitlines() if line.count('|') == 2]
    return [(run, count, value) for run, count, value in rows]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n', maxsplit=1)[0])
    parser.add_argument('before', type=Path, help='the baseline checkout')
    parser.add_argument('after', type=Path, help='the checkout that must publish the same bytes')
    parser.add_argument('--batch', action='store_true',
                        help="the batch's trajectories instead of the simulator's messages")
    args = parser.parse_args()
    child, unit = (BATCH_CHILD, 'runs') if args.batch else (CHILD, 'messages')
    before, after = digests(args.before, child), digests(args.after, child)
    same = True
    for (run, count_before, value_before), (_, count_after, value_after) in zip(before, after, strict=True):
        equal = (count_before, value_before) == (count_after, value_after)
        same = same and equal
        print(f'{run}: {"same" if equal else "DIFFERENT"}\n  before {count_before} {unit} {value_before}\n'
              f'  after  {count_after} {unit} {value_after}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
