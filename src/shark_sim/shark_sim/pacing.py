"""How far the simulator may step: paced to the wall clock, free-running, or held by lockstep.

:class:`Pacing` turns a tick into a number of integration steps: as many as the
wall clock has gone (paced), or a fixed batch bounded by a real-time factor and a
start delay (free-running). :class:`LockstepGate` holds a free run at each input's
next period until that input has come, so the controllers see every frame however
loaded the machine. Sim times in s from the start, wall times in s of
``time.monotonic``; no ROS here, the node brings the clocks and the timers.
"""

from __future__ import annotations

from dataclasses import dataclass

from shark_sim.schedule import EPS


@dataclass(frozen=True)
class Pacing:
    """Steps per tick for the run's mode.

    Attributes:
        dt: The integration step, s.
        real_time: Paced to the wall clock; else free-running.
        paced_period: Wall time between two paced ticks, s: each output goes out within this of its time, and a
            setpoint that arrives while a tick runs waits at most one period's work.
        free_tick: The sim time one free-running tick advances, s; the node's /clock goes out after each.
        ticks_per_spin: Free-running ticks the node takes between two looks at its inputs.
        wall_start: Free-running: the wall time of the first step (a start delay after launch), s.
        max_factor: Free-running: at most this many sim seconds per wall second; 0 is unlimited.

    """

    dt: float
    real_time: bool
    paced_period: float = 0.001
    free_tick: float = 0.01
    ticks_per_spin: int = 1
    wall_start: float = 0.0
    max_factor: float = 0.0

    @property
    def steps_per_tick(self) -> int:
        """Steps a free-running tick takes when nothing holds it."""
        return max(1, round(self.free_tick / self.dt))

    def paced_steps(self, behind: float) -> int:
        """Paced: the steps for ``behind`` s of wall time not yet simulated, at most ten ticks' worth: a late node
        catches up at ten times real time, never in a burst the controllers' wall-clock timers cannot follow."""
        return max(0, min(int(behind / self.dt), round(10 * self.paced_period / self.dt)))

    def free_steps(self, sim_time: float, wall: float) -> int:
        """Free-running: a tick's steps, or none before the start or ahead of the real-time factor."""
        if wall < self.wall_start or (self.max_factor and sim_time >= self.max_factor * (wall - self.wall_start)):
            return 0
        return self.steps_per_tick


class LockstepGate:
    """Lockstep's inputs: which sim time each was last seen for, and where stepping must wait.

    Args:
        periods: Each input's name and the sim time between two of it, s.
        start: Sim time 0 on the inputs' clock (their stamps' time of the first step), s.

    Until :meth:`lock_on_graph` the gate holds at t = 0: the controllers' timers start on
    sim time 0, and stepping before their first inputs arrive would run the first frames
    on whatever happened to be there.
    """

    def __init__(self, periods: dict[str, float], start: float = 0.0) -> None:
        self._periods = dict(periods)
        self._start = start
        self._stamps: dict[str, float | None] = dict.fromkeys(self._periods)
        self.graph_complete = False
        self.held_since: float | None = None  # wall time stepping began to wait, s

    def lock_on_graph(self) -> None:
        """Every input has a publisher: the ones for t = 0 are in, the first to wait for is a period on."""
        self.graph_complete = True
        self._stamps = dict.fromkeys(self._periods, self._start)
        self.held_since = None

    def note(self, name: str, stamp: float) -> None:
        """Input ``name`` has come for the sim time of its ``stamp`` (s, on the inputs' clock)."""
        self._stamps[name] = stamp

    def hold_point(self) -> float | None:
        """Sim time (s) at which stepping waits for the next inputs; None: not locked, nothing to wait for."""
        if not self.graph_complete:
            return 0.0
        due = [stamp + self._periods[name] for name, stamp in self._stamps.items() if stamp is not None]
        if len(due) < len(self._stamps):
            return None
        return min(due) - self._start

    def steps_allowed(self, sim_time: float, dt: float, limit: int, wall: float) -> int:
        """Steps of ``dt`` (s) up to the hold point, at most ``limit``; 0 (and the wait noted) while held."""
        hold = self.hold_point()
        if hold is None:
            return limit
        steps = min(limit, round((hold - sim_time) / dt))
        if steps > 0:
            return steps
        if self.held_since is None:
            self.held_since = wall
        return 0

    def resumes(self, sim_time: float, dt: float) -> bool:
        """Whether a held run may step again, its inputs now in; the wait then ends."""
        hold = self.hold_point()
        if self.held_since is None or hold is None or round((hold - sim_time) / dt) <= 0:
            return False
        self.held_since = None
        return True

    def timed_out(self, sim_time: float, wall: float, timeout: float) -> list[str] | None:
        """The inputs waited for at ``sim_time`` once the wait passes ``timeout`` (s); the gate then unlocks.

        It locks again input by input as they come back (:meth:`note`). None while the wait
        is within the timeout, or when nothing is held.
        """
        if not self.graph_complete or self.held_since is None or wall - self.held_since <= timeout:
            return None
        late = [name for name, stamp in self._stamps.items()
                if stamp is not None and stamp + self._periods[name] - self._start <= sim_time + EPS]
        self._stamps = dict.fromkeys(self._periods)
        self.held_since = None
        return late

