"""The firmware's failsafes: triggers, reporting once, the latch, and the surfacing drive."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shark_description.parameters import SharkParameters
from shark_sim.failsafe import Cause, FailsafeConfig, Mode, Monitor, SurfacingDrive, commanded, step

CONFIG = FailsafeConfig(command_timeout=2.0, depth_limit=25.0, low_fraction=0.2)


def run(monitor: Monitor, times: np.ndarray, depth: float = 5.0, charge: float = 0.9,
        config: FailsafeConfig = CONFIG) -> tuple[Monitor, list[tuple[float, str]]]:
    said = []
    for t in times:
        update = step(monitor, config, float(t), depth, charge)
        monitor = update.monitor
        said += [(float(t), text) for text in update.reports]
    return monitor, said


def test_no_command_timeout_before_the_first_command_or_when_disabled() -> None:
    monitor, said = run(Monitor(), np.arange(0.0, 30.0, 0.1))
    assert monitor.mode is Mode.NORMAL
    assert not said
    off = FailsafeConfig(command_timeout=0.0)
    monitor, said = run(commanded(Monitor(), 0.0), np.arange(0.0, 30.0, 0.1), config=off)
    assert monitor.mode is Mode.NORMAL


def test_commands_that_stop_trigger_surfacing_once() -> None:
    monitor = Monitor()
    said = []
    for t in np.arange(0.0, 10.0, 0.01):
        if t < 3.0 and round(t * 100) % 10 == 0:  # 10 Hz of commands until the source dies at 3 s
            monitor = commanded(monitor, float(t))
        update = step(monitor, CONFIG, float(t), 5.0, 0.9)
        monitor = update.monitor
        said += [(float(t), text) for text in update.reports]
    assert monitor.mode is Mode.SURFACING
    assert monitor.causes == Cause.COMMAND_TIMEOUT
    assert len(said) == 1
    when, text = said[0]
    assert when == pytest.approx(2.9 + 2.0, abs=0.011)  # the last command, then the timeout, to a step
    assert 'no command' in text
    assert 'surfacing' in text


def test_the_depth_limit_and_a_low_battery_each_trigger_and_add_their_cause() -> None:
    monitor, said = run(Monitor(), np.array([0.0, 0.1]), depth=25.5)
    assert monitor.mode is Mode.SURFACING
    assert monitor.causes == Cause.DEPTH_LIMIT
    assert len(said) == 1
    assert 'depth limit' in said[0][1]
    monitor, more = run(monitor, np.array([0.2, 0.3, 0.4]), depth=20.0, charge=0.15)
    assert monitor.causes == Cause.DEPTH_LIMIT | Cause.LOW_BATTERY
    assert len(more) == 1
    assert 'battery at 15.00 %' in more[0][1]


def test_the_failsafe_latches_and_ends_at_the_surface() -> None:
    monitor, _ = run(Monitor(), np.array([0.0]), charge=0.1)
    monitor, said = run(monitor, np.arange(0.1, 5.0, 0.1), charge=0.1)
    assert monitor.mode is Mode.SURFACING
    assert not said, 'reported once'
    monitor, said = run(monitor, np.array([5.0]), depth=0.2, charge=0.1)
    assert monitor.mode is Mode.SURFACED
    assert len(said) == 1
    assert 'at the surface' in said[0][1]
    monitor, said = run(monitor, np.arange(5.1, 8.0, 0.1), depth=3.0, charge=0.1)
    assert monitor.mode is Mode.SURFACED
    assert not said


def test_the_drive_climbs_from_where_the_actuators_were(params: SharkParameters) -> None:
    tail = np.array([0.1, -0.2, 0.3])
    drive = SurfacingDrive(params, CONFIG, tail, weight=0.02)
    frame = 1.0 / params.joint_servo.update_rate
    positions, _ = drive.tail(Mode.SURFACING, frame)
    assert np.abs(positions - tail).max() <= params.joint_servo.rate_limit * frame + 1e-12, 'no jump'
    beat = [drive.tail(Mode.SURFACING, frame)[0] for _ in range(round(3.0 / frame))]
    swing = np.ptp(np.array(beat)[-round(1.0 / frame):], axis=0)
    np.testing.assert_allclose(swing, 2 * np.array(params.gait.amplitudes), rtol=0.05)
    for _ in range(round(1.0 / frame)):
        still, rates = drive.tail(Mode.SURFACED, frame)
    np.testing.assert_allclose(still, 0.0, atol=1e-12)
    np.testing.assert_allclose(rates, 0.0, atol=1e-12)
    assert np.all(drive.fins == CONFIG.fin_angle)
    assert CONFIG.fin_angle < 0.0, 'fins up: the shark climbs'
    # The weight runs aft on the stepper's profile: 60 mm at 10 mm/s with 0.5 s ramps takes about 6.5 s.
    travel_rate = params.barycenter.max_step_rate * params.barycenter.screw_lead / (
        2 * math.pi / params.barycenter.step_angle * params.barycenter.microsteps)
    t, weight, moving = 0.0, 0.02, True
    while moving:
        weight, moving = drive.weight(0.01)
        t += 0.01
    assert weight == pytest.approx(CONFIG.weight_position, abs=2e-6)
    ramp = params.barycenter.max_step_rate / params.barycenter.max_step_acceleration
    assert t == pytest.approx(0.06 / travel_rate + ramp, abs=0.05)
