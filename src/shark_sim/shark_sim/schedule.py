"""When the simulator's outputs are due: each on its own rate, each sample held for its part's latency.

Times are sim seconds from the start, steps are counts of the integration step
``dt`` (s). An output is due at the first step whose time reaches its due time
within :data:`EPS`; a sample waits in a queue on its release time (its
measurement time plus the part's latency), ties released in the order taken.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

EPS = 1e-12  # sim time (s) within which an output or a release counts as due

Key = TypeVar('Key')
Item = TypeVar('Item')


BLOCK = 1024  # due times and steps worked out at once, per output


@dataclass
class _Output(Generic[Key]):
    key: Key
    period: float  # s
    count: int  # outputs made; the next is due at count * period, so rounding never accumulates
    due_time: float  # count * period, s
    due_step: int  # the first step count whose time reaches the due time
    # The due times (s) and steps of counts first to first + BLOCK - 1, worked out together (:func:`_due_block`).
    first: int = 0
    times: list[float] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)


class OutputSchedule(Generic[Key, Item]):
    """Periodic outputs, first due at t = 0, and the samples waiting for their release.

    Args:
        dt: The integration step, s.

    """

    def __init__(self, dt: float) -> None:
        self._dt = dt
        self._outputs: list[_Output[Key]] = []
        self._first_due = 0  # the least of the outputs' due steps
        self._pending: list[tuple[float, int, int, Item]] = []  # (release s, its step, order, item)
        self._order = itertools.count()

    def add(self, key: Key, period: float) -> None:
        """An output every ``period`` s from t = 0, in the order added among those due at one step."""
        self._outputs.append(_Output(key, period, 0, 0.0, 0))
        self._first_due = 0

    def step_reaching(self, steps: int, time: float) -> int:
        """The first step count after ``steps`` at which sim time reaches ``time`` (s)."""
        step = max(steps + 1, math.ceil((time - EPS) / self._dt) - 1)
        while step * self._dt + EPS < time:
            step += 1
        return step

    def next_event(self, steps: int) -> int:
        """The first step count after ``steps`` at which an output is due or a sample is released."""
        # Each output's step is worked out once, when its due time moves (and the least of them with it);
        # step_reaching is monotonic in ``steps``, so the earliest of them, or else the next step, is the
        # same as working each out anew.
        first = self._first_due
        if self._pending and self._pending[0][1] < first:
            first = self._pending[0][1]
        return max(steps + 1, first)

    def due(self, time: float) -> list[Key]:
        """The outputs due at sim time ``time`` (s), each then scheduled one period on."""
        keys = []
        reached = time + EPS
        first = None
        for output in self._outputs:
            if reached >= output.due_time:
                output.count += 1
                k = output.count - output.first
                if k >= len(output.times):
                    output.first, k = output.count, 0
                    output.times, output.steps = _due_block(output.count, output.period, self._dt)
                output.due_time, output.due_step = output.times[k], output.steps[k]
                keys.append(output.key)
            if first is None or output.due_step < first:
                first = output.due_step
        if first is not None:
            self._first_due = first
        return keys

    def hold(self, release: float, item: Item) -> None:
        """Keep ``item`` until sim time ``release`` (s)."""
        heapq.heappush(self._pending, (release, self.step_reaching(0, release), next(self._order), item))

    def released(self, time: float) -> list[Item]:
        """The items whose release time is reached at ``time`` (s), in release order, taken off the queue."""
        out = []
        while self._pending and self._pending[0][0] <= time + EPS:
            out.append(heapq.heappop(self._pending)[3])
        return out


def _due_block(first: int, period: float, dt: float) -> tuple[list[float], list[int]]:
    """Due times (s) and steps of the outputs ``first`` to ``first + BLOCK - 1`` of one ``period`` (s): for each,
    ``count * period`` and ``step_reaching(0, that)``, the same numbers worked out for the block at once (a call
    of step_reaching per output was a fifth of the schedule's time)."""
    times = np.arange(first, first + BLOCK, dtype=np.float64) * period
    steps = np.maximum(np.ceil((times - EPS) / dt).astype(np.int64) - 1, 1)
    short = steps * dt + EPS < times
    while short.any():
        steps += short
        short = steps * dt + EPS < times
    return times.tolist(), steps.tolist()
