"""The output schedule: outputs on their own rates, samples released after their latency, in order."""

from __future__ import annotations

from shark_sim.schedule import BLOCK, OutputSchedule

DT = 0.001


def test_outputs_fall_due_at_their_rates_from_t_0() -> None:
    schedule: OutputSchedule[str, str] = OutputSchedule(DT)
    schedule.add('imu', 0.01)
    schedule.add('depth', 0.05)
    due = {}
    for step in range(101):
        for key in schedule.due(step * DT):
            due.setdefault(key, []).append(step)
    assert due['imu'] == list(range(0, 101, 10))
    assert due['depth'] == [0, 50, 100]


def test_next_event_is_the_nearest_output_or_release() -> None:
    schedule: OutputSchedule[str, str] = OutputSchedule(DT)
    schedule.add('imu', 0.01)
    schedule.due(0.0)
    assert schedule.next_event(0) == 10
    schedule.hold(0.004, 'sample')
    assert schedule.next_event(0) == 4
    assert schedule.next_event(7) == 8, 'a release already past is due at the next step'


def test_held_items_leave_in_release_order_ties_in_the_order_held() -> None:
    schedule: OutputSchedule[str, str] = OutputSchedule(DT)
    schedule.hold(0.040, 'pressure')
    schedule.hold(0.010, 'imu')
    schedule.hold(0.010, 'mag')
    assert schedule.released(0.009) == []
    assert schedule.released(0.010) == ['imu', 'mag']
    assert schedule.released(1.0) == ['pressure']
    assert schedule.released(2.0) == []


def test_a_long_run_stays_on_the_grid() -> None:
    # Due times are whole periods from 0, not sums of periods: a sum of 0.02 s drifts off the 1 ms grid
    # by a step within a minute.
    schedule: OutputSchedule[str, str] = OutputSchedule(DT)
    schedule.add('odom', 0.02)
    due = [step for step in range(200_001) if schedule.due(step * DT)]
    assert due == list(range(0, 200_001, 20))


def test_outputs_fall_due_where_step_reaching_puts_them_across_blocks() -> None:
    # Due steps are worked out a block at a time; each must be the step step_reaching gives its due time.
    for dt, period in ((0.001, 0.01), (0.0005, 1 / 30), (1 / 3000, 0.0123), (0.002, 1 / 7), (0.00137, 0.00137)):
        schedule: OutputSchedule[str, str] = OutputSchedule(dt)
        schedule.add('out', period)
        reference: OutputSchedule[str, str] = OutputSchedule(dt)
        due, step, count = [], 0, 0
        while count < 2 * BLOCK + 5:
            if schedule.due(step * dt):
                due.append(step)
                count += 1
            step = schedule.next_event(step)
        assert due == [0] + [reference.step_reaching(0, k * period) for k in range(1, len(due))], (dt, period)
