"""The robot's failsafes, as its STM32 firmware would run them (ArduSub's are the model).

Three triggers, each from what the firmware itself can see:

- command timeout: no command (gait or weight) for ``command_timeout`` s after
  the first one: the autopilot or the mission died (ArduSub's pilot-input
  failsafe, FS_PILOT_INPUT with FS_PILOT_TIMEOUT);
- depth limit: the depth meter reads deeper than ``depth_limit`` m (ArduSub's
  depth fence, FENCE_ALT_MIN);
- low battery: the fuel gauge's state of charge falls below ``low_fraction``
  (ArduSub's BATT_LOW_MAH with its surface action, BATT_FS_LOW_ACT).

Any of them puts the robot in its surfacing configuration, which it keeps (the
failsafe latches, as ArduSub's surface action holds until the pilot re-arms):
the tail beats at ``surfacing_frequency`` straight ahead, both fins turn up, the
weight runs aft; once the depth meter reads less than ``surfaced_depth`` the tail
stops straight and the robot floats. A neutrally buoyant shark needs the tail to
climb: with the tail stopped it would hover where it was. Each trigger is
reported once (:attr:`FailsafeUpdate.reports`); a later different trigger adds
its cause and is reported too.

All times are sim seconds; the monitor is a pure value, stepped by :func:`step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum, IntFlag

import numpy as np
from numpy.typing import NDArray

from shark_control import gait, stepper
from shark_description.parameters import SharkParameters

FloatArray = NDArray[np.float64]


class Cause(IntFlag):
    """What triggered (bits of FailsafeStatus.causes)."""

    NONE = 0
    COMMAND_TIMEOUT = 1
    DEPTH_LIMIT = 2
    LOW_BATTERY = 4


class Mode(Enum):
    """The firmware's state (FailsafeStatus.state)."""

    NORMAL = 0
    SURFACING = 1
    SURFACED = 2


@dataclass(frozen=True)
class FailsafeConfig:
    """Trigger thresholds and the surfacing configuration.

    Attributes:
        command_timeout: s without a command before the failsafe; 0 disables it.
        depth_limit: m; deeper readings trigger (inf: off, as ArduSub's depth fence is by default).
        low_fraction: State of charge (0 to 1) below which the battery is low; 0 disables it.
        surfacing_frequency: Tail-beat frequency while surfacing, Hz.
        fin_angle: Both fins while surfacing, rad (negative: leading edge up, the shark climbs).
        weight_position: The weight while surfacing, m (negative: aft, nose up).
        surfaced_depth: m; shallower readings count as at the surface.

    """

    command_timeout: float = 0.0
    depth_limit: float = math.inf
    low_fraction: float = 0.2
    surfacing_frequency: float = 1.0
    fin_angle: float = -math.radians(15.0)
    weight_position: float = -0.04
    surfaced_depth: float = 0.3


@dataclass(frozen=True)
class Monitor:
    """The failsafe's state: mode, causes so far, the last command's time (None: none yet)."""

    mode: Mode = Mode.NORMAL
    causes: Cause = Cause.NONE
    last_command: float | None = None

    @property
    def active(self) -> bool:
        """Whether the firmware has taken the actuators."""
        return self.mode is not Mode.NORMAL


@dataclass(frozen=True)
class FailsafeUpdate:
    """A step's outcome: the new monitor and what to say (empty when nothing changed)."""

    monitor: Monitor
    reports: tuple[str, ...]
    changed: bool


def commanded(monitor: Monitor, t: float) -> Monitor:
    """A command arrived at sim time ``t`` (s)."""
    return replace(monitor, last_command=t)


def step(monitor: Monitor, config: FailsafeConfig, t: float, depth: float, charge_fraction: float) -> FailsafeUpdate:
    """Check the triggers at sim time ``t`` (s) with the depth meter's ``depth`` (m) and the gauge's fraction."""
    silence = None if monitor.last_command is None else t - monitor.last_command  # s since the last command
    timed_out = config.command_timeout > 0.0 and silence is not None and silence > config.command_timeout
    too_deep = math.isfinite(depth) and depth > config.depth_limit
    low = charge_fraction < config.low_fraction
    if not (timed_out or too_deep or low) and monitor.mode is Mode.NORMAL and not monitor.causes:
        # Nothing triggers and nothing has: the usual reading, decided on the numbers alone (the cause flags'
        # operators are Python code, and the firmware checks 20 readings a sim second).
        return FailsafeUpdate(monitor, (), False)
    new = Cause.NONE
    reports = []
    if timed_out and silence is not None and not monitor.causes & Cause.COMMAND_TIMEOUT:
        new |= Cause.COMMAND_TIMEOUT
        reports.append(f'failsafe: no command for {silence:.2f} s (command_timeout '
                       f'{config.command_timeout:g} s)')
    if too_deep and not monitor.causes & Cause.DEPTH_LIMIT:
        new |= Cause.DEPTH_LIMIT
        reports.append(f'failsafe: depth {depth:.2f} m beyond the depth limit {config.depth_limit:g} m')
    if low and not monitor.causes & Cause.LOW_BATTERY:
        new |= Cause.LOW_BATTERY
        reports.append(f'failsafe: battery at {100 * charge_fraction:.2f} % charge, below the low level '
                       f'{100 * config.low_fraction:g} %')
    causes = monitor.causes | new
    mode = monitor.mode
    if causes and mode is Mode.NORMAL:
        mode = Mode.SURFACING
    if mode is Mode.SURFACING and math.isfinite(depth) and depth < config.surfaced_depth:
        mode = Mode.SURFACED
        reports.append(f'failsafe: at the surface (depth {depth:.2f} m); tail stopped')
    if reports and mode is Mode.SURFACING:
        reports[-1] += f'; surfacing: tail at {config.surfacing_frequency:g} Hz, fins up, weight aft'
    updated = Monitor(mode, causes, monitor.last_command)
    return FailsafeUpdate(updated, tuple(reports), updated != monitor)


class SurfacingDrive:
    """The firmware's own actuation while a failsafe holds: gait, fins and weight, from where they were.

    The tail runs the gait law (:mod:`shark_control.gait`, the same as the gait node's)
    from the joints' present setpoints, so the servos are not thrown; the weight runs on
    the stepper's trapezoidal profile (:mod:`shark_control.stepper`) from where it was.

    Args:
        params: The robot.
        config: The surfacing configuration.
        tail: The tail joints' angles when the failsafe took over (3,), rad.
        weight: The weight's position then, m.

    """

    def __init__(self, params: SharkParameters, config: FailsafeConfig, tail: FloatArray, weight: float) -> None:
        self._law = gait.law_vector(params.gait, params.joint_servo)
        self._gait = np.zeros(gait.N_GAIT_STATE)
        self._gait[gait.S_SETPOINT:gait.S_SETPOINT + 3] = tail
        self._config = config
        self._stepper_config = stepper.StepperConfig.from_parameters(params.barycenter)
        target = min(max(config.weight_position, -params.barycenter.travel), params.barycenter.travel)
        self._stepper = stepper.StepperState(position=float(self._stepper_config.to_steps(weight)), velocity=0.0,
                                             target=self._stepper_config.to_steps(target),
                                             mode=stepper.StepperMode.READY)
        self.fins = np.full(2, min(max(config.fin_angle, -params.fin_servo.angle_limit), params.fin_servo.angle_limit))

    def tail(self, mode: Mode, dt: float) -> tuple[FloatArray, FloatArray]:
        """The tail's next setpoint, ``dt`` s on: positions and rates (3,), rad, rad/s."""
        beating = 1.0 if mode is Mode.SURFACING else 0.0
        command = np.array([self._config.surfacing_frequency * beating, 0.0, beating])
        self._gait, kin = gait.gait_update(self._gait, command, self._law, dt)
        return kin[:3].copy(), kin[3:6].copy()

    def weight(self, dt: float) -> tuple[float, bool]:
        """The weight's position (m) ``dt`` s on, and whether it is still moving."""
        self._stepper = stepper.update(self._stepper, self._stepper_config, dt)
        return self._stepper.position_m(self._stepper_config), self._stepper.moving()
