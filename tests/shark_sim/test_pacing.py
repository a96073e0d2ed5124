"""Pacing and the lockstep gate: how far a tick may step, and where lockstep waits."""

from __future__ import annotations

import pytest

from shark_sim.pacing import LockstepGate, Pacing

DT = 0.001
PERIODS = {'tail': 0.02, 'fins': 0.02, 'weight': 0.01}


def test_paced_steps_catch_up_at_most_ten_ticks() -> None:
    pacing = Pacing(DT, real_time=True)
    assert pacing.paced_steps(0.0049) == 4
    assert pacing.paced_steps(-0.002) == 0, 'ahead of the wall clock: wait'
    assert pacing.paced_steps(5.0) == 10, 'far behind: ten 1 ms ticks at most, not a stall'
    assert Pacing(0.0005, real_time=True).paced_steps(5.0) == 20, 'the same sim time at a finer step'


def test_free_running_waits_for_the_start_and_the_real_time_factor() -> None:
    pacing = Pacing(DT, real_time=False, wall_start=100.0, max_factor=2.0)
    assert pacing.steps_per_tick == 10, 'a free tick is 10 ms of sim time'
    assert pacing.free_steps(0.0, wall=99.9) == 0, 'before the start delay is over'
    assert pacing.free_steps(1.9, wall=101.0) == 10
    assert pacing.free_steps(2.0, wall=101.0) == 0, 'two sim seconds per wall second at most'
    assert Pacing(DT, real_time=False).free_steps(1e6, wall=0.0) == 10, 'no factor: unlimited'


def test_gate_holds_at_zero_until_the_graph_is_complete() -> None:
    gate = LockstepGate(PERIODS)
    assert gate.steps_allowed(0.0, DT, 10, wall=5.0) == 0
    assert gate.held_since == 5.0
    assert gate.timed_out(0.0, wall=1e9, timeout=1.0) is None, 'no timeout before the graph is complete'
    gate.lock_on_graph()
    assert gate.hold_point() == pytest.approx(0.01), 'the inputs for t = 0 are in; the weight is due first'
    assert gate.steps_allowed(0.0, DT, 10, wall=6.0) == 10


def test_gate_waits_at_each_inputs_next_period_and_resumes_when_it_comes() -> None:
    gate = LockstepGate(PERIODS, start=50.0)  # stamps on a clock whose sim time 0 is 50 s
    gate.lock_on_graph()
    assert gate.steps_allowed(0.005, DT, 10, wall=1.0) == 5, 'up to the weight at 0.01 s, not past it'
    assert gate.steps_allowed(0.01, DT, 10, wall=1.0) == 0
    assert not gate.resumes(0.01, DT), 'nothing new has come'
    gate.note('weight', 50.01)
    assert gate.resumes(0.01, DT)
    assert gate.held_since is None
    assert gate.steps_allowed(0.01, DT, 20, wall=1.1) == 10, 'now the tail and fins at 0.02 s bound it'


def test_gate_runs_on_after_the_timeout_naming_the_late_inputs_and_locks_again() -> None:
    gate = LockstepGate(PERIODS)
    gate.lock_on_graph()
    gate.note('weight', 0.01)
    assert gate.steps_allowed(0.02, DT, 10, wall=2.0) == 0
    assert gate.timed_out(0.02, wall=2.5, timeout=1.0) is None, 'within the timeout: keep waiting'
    assert gate.timed_out(0.02, wall=3.5, timeout=1.0) == ['tail', 'fins', 'weight']
    assert gate.hold_point() is None, 'unlocked: nothing to wait for'
    assert gate.steps_allowed(0.02, DT, 10, wall=3.6) == 10
    for name, stamp in (('tail', 0.04), ('fins', 0.04), ('weight', 0.03)):
        gate.note(name, stamp)
    assert gate.hold_point() == pytest.approx(0.04), 'every input back: locked again'
