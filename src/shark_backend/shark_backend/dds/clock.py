"""ROS time: Time, Duration, and a clock that follows /clock when use_sim_time is set."""

from __future__ import annotations

import time
from enum import Enum
from typing import Any

from shark_backend.dds.messages import message_class

TimeMsg = message_class('builtin_interfaces/msg/Time')
_NS = 1_000_000_000


class ClockType(Enum):
    """Which time a clock keeps."""

    ROS_TIME = 1
    SYSTEM_TIME = 2
    STEADY_TIME = 3


class Duration:
    """A span of time in nanoseconds."""

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0) -> None:
        self.nanoseconds = round(seconds * _NS) + int(nanoseconds)

    def __repr__(self) -> str:
        return f'Duration(nanoseconds={self.nanoseconds})'

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Duration) and other.nanoseconds == self.nanoseconds

    def __hash__(self) -> int:
        return hash(self.nanoseconds)


class Time:
    """A point in time (ns since the epoch, or since sim start)."""

    def __init__(self, *, seconds: float = 0.0, nanoseconds: int = 0,
                 clock_type: ClockType = ClockType.SYSTEM_TIME) -> None:
        # Most times are made from nanoseconds alone (a clock's now, a message's stamp): no float to round.
        self.nanoseconds = round(seconds * _NS) + int(nanoseconds) if seconds else int(nanoseconds)
        self.clock_type = clock_type

    def to_msg(self) -> Any:
        """builtin_interfaces/msg/Time."""
        return TimeMsg(sec=self.nanoseconds // _NS, nanosec=self.nanoseconds % _NS)

    @classmethod
    def from_msg(cls, msg: Any, clock_type: ClockType = ClockType.ROS_TIME) -> Time:
        """From builtin_interfaces/msg/Time."""
        return cls(nanoseconds=int(msg.sec) * _NS + int(msg.nanosec), clock_type=clock_type)

    def seconds_nanoseconds(self) -> tuple[int, int]:
        """(sec, nanosec)."""
        return self.nanoseconds // _NS, self.nanoseconds % _NS

    def __repr__(self) -> str:
        return f'Time(nanoseconds={self.nanoseconds}, clock_type={self.clock_type.name})'


class Clock:
    """ROS time: wall time, or the last /clock sample once sim time is on (0 before it)."""

    # No lock: each of the two fields is written in one assignment and read in one (atomic in CPython, with
    # or without the GIL), and no reader needs the two to change together; the executor reads the clock at
    # every timer it looks at, thousands of times a second.
    def __init__(self) -> None:
        self.clock_type = ClockType.ROS_TIME
        self._sim = False
        self._sim_ns = 0

    @property
    def ros_time_is_active(self) -> bool:
        """Whether time follows /clock."""
        return self._sim

    def set_sim_time(self, active: bool) -> None:
        """Switch between wall time and /clock."""
        self._sim = active

    def set_sim_now(self, nanoseconds: int) -> None:
        """Take a /clock sample."""
        self._sim_ns = nanoseconds

    def now(self) -> Time:
        """Current ROS time."""
        return Time(nanoseconds=self.now_ns(), clock_type=self.clock_type)

    def now_ns(self) -> int:
        """Current ROS time, ns, without a Time made for it (the executor asks at every timer it looks at)."""
        return self._sim_ns if self._sim else time.time_ns()
