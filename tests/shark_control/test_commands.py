"""Commands wait for the ROS time of their stamp; stamped 0 they apply at the next tick."""

from __future__ import annotations

import pytest

from shark_backend import message
from shark_control.commands import AutopilotTicks, CommandQueue, HeldFrames

TimeMsg = message('builtin_interfaces/msg/Time')


def test_a_command_waits_for_its_stamp() -> None:
    queue = CommandQueue()
    queue.put(TimeMsg(sec=3, nanosec=0), 'cruise')
    assert queue.due(2_980_000_000) == []
    assert queue.due(3_000_000_000) == ['cruise'], 'due at the tick on its stamp'
    assert queue.due(3_020_000_000) == [], 'handed over once'


def test_a_command_stamped_0_is_due_at_once() -> None:
    queue = CommandQueue()
    queue.put(TimeMsg(sec=0, nanosec=0), 'from the command line')
    assert queue.due(0) == ['from the command line']


def test_commands_sent_ahead_come_out_in_stamp_order_whatever_order_they_came_in() -> None:
    queue = CommandQueue()
    queue.put(TimeMsg(sec=28, nanosec=0), 'turn')
    queue.put(TimeMsg(sec=3, nanosec=0), 'cruise')
    queue.put(TimeMsg(sec=3, nanosec=0), 'cruise, corrected')
    assert queue.due(10_000_000_000) == ['cruise', 'cruise, corrected'], 'same stamp: arrival order'
    assert queue.due(30_000_000_000) == ['turn']


MS = 1_000_000


def test_a_frame_waits_for_the_autopilots_last_tick_before_it() -> None:
    ticks = AutopilotTicks(20.0)  # ticks at 50, 100, ... ms; their commands act from the next frame on
    assert ticks.ready(0)
    assert ticks.ready(50 * MS), 'no tick before the first period'
    assert not ticks.ready(50 * MS + 1)
    ticks.done(50 * MS)
    assert ticks.ready(60 * MS)
    assert ticks.ready(100 * MS)
    assert not ticks.ready(120 * MS), 'the tick at 100 ms is not done yet'
    with pytest.raises(ValueError, match=r'^lockstep_autopilot_rate: must be a positive rate, got 0.0 Hz'):
        AutopilotTicks(0.0)


def test_held_frames_run_when_the_tick_is_done_or_late_on_the_next_timer() -> None:
    ran: list[tuple[str, int]] = []
    frames = HeldFrames({'tail': lambda t: ran.append(('tail', t)), 'fins': lambda t: ran.append(('fins', t))},
                        AutopilotTicks(20.0))
    frames.fire('tail', 40 * MS)
    assert ran == [('tail', 40 * MS)], 'before the first tick: at once'
    frames.fire('tail', 60 * MS)
    frames.fire('fins', 60 * MS)
    assert frames.held == {'tail': 60 * MS, 'fins': 60 * MS}
    frames.tick_done(50 * MS)
    assert ran[1:] == [('tail', 60 * MS), ('fins', 60 * MS)]
    assert not frames.held
    frames.fire('tail', 120 * MS)  # the tick at 100 ms never comes
    frames.fire('tail', 140 * MS)
    assert ran[3:] == [('tail', 120 * MS)], 'late rather than never; the next one waits again'
    assert frames.held == {'tail': 140 * MS}


def test_without_an_autopilot_every_frame_runs_when_its_timer_fires() -> None:
    ran: list[int] = []
    frames = HeldFrames({'tail': ran.append})
    frames.fire('tail', 60 * MS)
    frames.tick_done(50 * MS)
    assert ran == [60 * MS]
