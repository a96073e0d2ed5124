"""Do two checkouts' simulators publish the same bytes? The check beside a speed change that must not change them.

    git worktree add --detach /tmp/before <rev>
    .venv/bin/python benchmarks/outputs_ab.py /tmp/before .

Each checkout runs, in a fresh process importing its packages (``src/<pkg>``), three
swimming runs of :class:`shark_sim.simulation.Simulation` with no transport: 30 s over a
flat seabed, 30 s and 20 s over the default reef (the second near enough to touch it), the
tail and fins set every third chunk, the weight moved and stopped, in chunks of 1 to 33
steps. Each run's digest is the sha256 of every message's topic and CDR bytes in emit
order, every notice, and the final state. Prints the digests side by side; exits 1 if
any differ. Both checkouts need ``Simulation`` with its ``notify`` and ``set_weight(moving=)`` (becccd0 has them).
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


def digests(checkout: Path) -> list[tuple[str, str, str]]:
    """(run, messages, sha256) of each run in ``checkout``."""
    path = pythonpath(checkout)
    done = subprocess.run([sys.executable, '-c', CHILD], env={**os.environ, 'PYTHONPATH': path}, cwd=checkout,
                          capture_output=True, text=True, timeout=600, check=True)
    rows = [line.split('|') for line in done.stdout.splitlines() if line.count('|') == 2]
    return [(run, count, value) for run, count, value in rows]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n', maxsplit=1)[0])
    parser.add_argument('before', type=Path, help='the baseline checkout')
    parser.add_argument('after', type=Path, help='the checkout that must publish the same bytes')
    args = parser.parse_args()
    before, after = digests(args.before), digests(args.after)
    same = True
    for (run, count_before, value_before), (_, count_after, value_after) in zip(before, after, strict=True):
        equal = (count_before, value_before) == (count_after, value_after)
        same = same and equal
        print(f'{run}: {"same" if equal else "DIFFERENT"}\n  before {count_before} messages {value_before}\n'
              f'  after  {count_after} messages {value_after}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
