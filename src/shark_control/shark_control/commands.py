"""When commands act: the command topics' QoS (``gait/command``, ``barycenter/command``), one
profile for both ends, the queue holding a command until its stamp, and the hold on the autopilot's ticks.

Commands are state, not a stream: the one in force is the last one sent. Both
ends are reliable and transient local, so a node that starts (or restarts) after
a command went out still gets it, whatever order the processes start in. Ten deep
at both ends: a burst sent while a subscriber is still being matched is resent
from the writer's history in full, each command checked (and a bad one refused
and logged) rather than collapsed into the newest; a late joiner takes the last
ten in order and ends on the newest. A transient-local reader matches only
transient-local writers, so from the command line:
``ros2 topic pub --once --qos-durability transient_local /gait/command ...``.

A command takes effect at the ROS time of its header stamp: the controllers check it
at once (a bad one is refused and logged on arrival), hold a valid one until their
first tick at or after its stamp, and apply a command stamped 0 (as ``ros2 topic
pub`` sends them) at their next tick. On sim time this makes the outcome of a
command stream a function of sim time alone, not of when a process happened to see
a sample: the mission sends each phase's commands ahead of the phase, stamped with
its start, and the controllers' ticks fall on the sim-time grid (rcl's timer
schedule), so the same commands act at the same tick in every run. Applying on
arrival instead would race the free-running simulator: which tick a command reached
would depend on the machine's load. A command sent in closed loop (the autopilot's, a
nanosecond after its tick) cannot be sent ahead, so there the controllers hold each
frame until the autopilot has marked its ticks before it done (:class:`AutopilotTicks`,
:class:`HeldFrames`).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from typing import Any

from shark_backend import DurabilityPolicy, QoSProfile, ReliabilityPolicy, Time

COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# autopilot/pose closes each autopilot tick (AutopilotTicks). Transient local, so a controller whose
# subscription matched the autopilot after its first tick still learns that tick was done; a volatile
# subscriber (the simulator, ros2 topic echo) matches it too.
AUTOPILOT_POSE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)


class CommandQueue:
    """Valid commands waiting for their stamp: ``due(now_ns)`` hands over those whose time has come, in order."""

    def __init__(self) -> None:
        self._waiting: list[tuple[int, int, Any]] = []  # (stamp ns, arrival, command)
        self._arrivals = 0

    def put(self, stamp: Any, command: Any) -> None:
        """Hold ``command`` for the ROS time of ``stamp`` (builtin_interfaces/Time; 0: the next tick)."""
        self._arrivals += 1  # same stamp: arrival order
        bisect.insort(self._waiting, (Time.from_msg(stamp).nanoseconds, self._arrivals, command),
                      key=lambda entry: entry[:2])

    def due(self, now_ns: int) -> list[Any]:
        """The commands stamped at or before ``now_ns``, oldest stamp first; they leave the queue."""
        count = bisect.bisect_right(self._waiting, now_ns, key=lambda entry: entry[0])
        ready = [command for _, _, command in self._waiting[:count]]
        del self._waiting[:count]
        return ready


class AutopilotTicks:
    """Lockstep with an autopilot: which of its ticks a controller's frame waits for.

    In a lockstepped free run the autopilot's command for its tick at t_a (stamped a
    nanosecond later) and the simulator's /clock for the controller's next frame come
    from different writers, and nothing orders the two at the controller: the same run
    applied the command at one frame or the next (a survey diverged at 53 s that way).
    The autopilot sends its tick's commands and then ``autopilot/pose`` stamped with the
    tick; a frame at t runs once the pose of the autopilot's last tick before t has come,
    so every command stamped before t is in. The autopilot ticks every ``1/rate`` s of
    sim time from its start at 0, the first tick one period on (rcl's timers).

    Args:
        rate: The autopilot's update rate, Hz.

    """

    def __init__(self, rate: float) -> None:
        if not (rate > 0.0 and math.isfinite(rate)):
            msg = f'lockstep_autopilot_rate: must be a positive rate, got {rate!r} Hz'
            raise ValueError(msg)
        self._period_ns = round(1e9 / rate)
        self._done_ns = -1  # stamp of the latest tick seen done, ns

    def done(self, stamp_ns: int) -> None:
        """The autopilot's tick stamped ``stamp_ns`` (ns) has sent everything it sends."""
        self._done_ns = max(self._done_ns, stamp_ns)

    def ready(self, frame_ns: int) -> bool:
        """Whether the frame at ``frame_ns`` (ns) has every autopilot tick before it done."""
        last = (frame_ns - 1) // self._period_ns * self._period_ns
        return last < self._period_ns or self._done_ns >= last


class HeldFrames:
    """A controller's frames, each run at once or held until the autopilot's ticks before it are done.

    ``frames`` maps each of the node's timers to the frame it runs (called with the
    frame's time, ns). Without ``ticks`` every frame runs when its timer fires. A held
    frame whose timer fires again runs late, before the new one: the simulator went on
    without it (its lockstep timed out, the autopilot gone), and a frame late is better
    than a frame lost.
    """

    def __init__(self, frames: dict[str, Callable[[int], None]], ticks: AutopilotTicks | None = None) -> None:
        self._frames = dict(frames)
        self._ticks = ticks
        self._held: dict[str, int] = {}

    @property
    def held(self) -> dict[str, int]:
        """The frames waiting, by timer, with their times (ns)."""
        return dict(self._held)

    def fire(self, timer: str, now_ns: int) -> None:
        """``timer`` fired at ``now_ns`` (ns): run its frame, or hold it for the autopilot."""
        late = self._held.pop(timer, None)
        if late is not None:
            self._frames[timer](late)
        if self._ticks is not None and not self._ticks.ready(now_ns):
            self._held[timer] = now_ns
            return
        self._frames[timer](now_ns)

    def tick_done(self, stamp_ns: int) -> None:
        """The autopilot's tick stamped ``stamp_ns`` (ns) is done: run the frames it held, in time order."""
        if self._ticks is None:
            return
        self._ticks.done(stamp_ns)
        for timer, at in sorted(self._held.items(), key=lambda item: item[1]):
            if self._ticks.ready(at):
                del self._held[timer]
                self._frames[timer](at)
