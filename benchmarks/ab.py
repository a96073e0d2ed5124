"""What the A/B benchmarks share: two checkouts, compared in alternated runs.

For the compiled kernels, whose runs last seconds, :class:`PairedRounds` keeps one worker
process per side alive and runs them one after the other, many rounds, in turns: each round's
ratio compares two measurements taken seconds apart, under the same load of the neighbours,
where a fresh process per run compares runs a minute apart. On the shared two-core machine
of docs/benchmarks.md's eighth session the same code's fresh-process medians moved by 15 %
(batch) and 37 % (bare model) from one set to the next, minutes apart; a checkout against
itself in paired rounds gave 0.991 (quartiles 0.951, 1.022) for the batch and 1.001 (0.999,
1.012) for the bare model.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

PACKAGES = ('shark_sim', 'shark_backend', 'shark_description', 'shark_control', 'shark_types', 'shark_bag')

# A worker's loop: ``measure()``, defined by the side's code before it, once per line on stdin.
_LOOP = '''
import sys as _sys
print('ready', flush=True)
for _line in _sys.stdin:
    print(repr(float(measure())), flush=True)
'''


def pythonpath(checkout: Path) -> str:
    """A PYTHONPATH that imports ``checkout``'s packages (its ``src/<pkg>``) before any installed ones.

    What PYTHONPATH held already follows them: under a sourced ROS 2, rclpy and the built messages.
    """
    inherited = [entry for entry in os.environ.get('PYTHONPATH', '').split(os.pathsep) if entry]
    return os.pathsep.join([*(str(checkout / 'src' / package) for package in PACKAGES), *inherited])


def checkouts_parser(doc: str, runs: int, after: str = 'the checkout to compare with it') -> argparse.ArgumentParser:
    """A parser taking the baseline checkout, the one compared with it, and ``--runs`` (``runs`` by default)."""
    parser = argparse.ArgumentParser(description=doc.split('\n', maxsplit=1)[0])
    parser.add_argument('before', type=Path, help='the baseline checkout')
    parser.add_argument('after', type=Path, help=after)
    parser.add_argument('--runs', type=int, default=runs, help='runs of each, alternated')
    return parser


@dataclass(frozen=True)
class Side:
    """One side of a paired comparison: a checkout and the code that defines its ``measure()``.

    The code runs once in the worker (imports, compiling or loading the kernels, a warm-up);
    ``measure()`` then returns one figure (larger is faster) each time it is called.
    """

    name: str
    checkout: Path
    code: str
    env: tuple[tuple[str, str], ...] = ()


class _Worker:
    def __init__(self, side: Side) -> None:
        env = {**os.environ, 'PYTHONPATH': pythonpath(side.checkout), **dict(side.env)}
        self._process = subprocess.Popen([sys.executable, '-c', side.code + _LOOP], env=env, cwd=side.checkout,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        stdin, stdout = self._process.stdin, self._process.stdout
        if stdin is None or stdout is None:  # never with both piped; for the type checker
            raise RuntimeError(f'{side.name}: the worker has no pipes')
        self._stdin, self._stdout = stdin, stdout
        line = stdout.readline()
        if line.strip() != 'ready':
            self._process.kill()
            self._process.wait()
            msg = f'{side.name}: the worker did not start (it printed {line!r}); its traceback is above'
            raise RuntimeError(msg)

    def measure(self) -> float:
        self._stdin.write('go\n')
        self._stdin.flush()
        return float(self._stdout.readline())

    def close(self) -> None:
        self._stdin.close()
        try:
            self._process.wait(60)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()


@contextmanager
def _workers(sides: list[Side]) -> Iterator[list[_Worker]]:
    with ExitStack() as stack:
        workers = []
        for side in sides:
            worker = _Worker(side)
            stack.callback(worker.close)
            workers.append(worker)
        yield workers


def paired_rounds(sides: list[Side], rounds: int, unit: str) -> dict[str, list[float]]:
    """Each side's figure from ``rounds`` rounds, the order turned about every round; prints as it goes.

    Then prints each side's median and, for every side after the first, the median and quartiles of
    its round-by-round ratio to the first: the figure to read.
    """
    results: dict[str, list[float]] = {side.name: [] for side in sides}
    with _workers(sides) as workers:
        for round_ in range(rounds):
            order = list(zip(sides, workers, strict=True))
            for side, worker in order if round_ % 2 == 0 else reversed(order):
                results[side.name].append(worker.measure())
            print(f'round {round_ + 1}/{rounds}: '
                  + ', '.join(f'{name} {values[-1]:.4g}' for name, values in results.items()), flush=True)
    base_name = sides[0].name
    for name, values in results.items():
        line = f'{name:22s} median {statistics.median(values):.4g} {unit}'
        if name != base_name and len(values) >= 2:
            ratios = [after / before for before, after in zip(results[base_name], values, strict=True)]
            low, _, high = statistics.quantiles(ratios, n=4)
            line += f'; paired ratio to {base_name} {statistics.median(ratios):.3f} (quartiles {low:.3f}, {high:.3f})'
        print(line)
    return results
