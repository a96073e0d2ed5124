"""The autopilot flying the model in-process: the graph's closed loop without processes or DDS.

Steps what the node graph runs, in the same order and at the same rates: the
vehicle and its servo bank (:class:`Vehicle`), the gait law once per servo frame
(as gait_node), the barycenter stepper at its rate (as barycenter_node, homed),
the sensor suite at each part's rate with its latency (as sim_node), and the
autopilot (:mod:`shark_control.autopilot`) at its rate on the sensor readings
alone, its command acting from the next servo frame. It is where the autopilot's
gains are tuned before the graph confirms them (tests/integration).

The seabed is a :class:`shark_sim.terrain.HeightMap` (flat, the procedural reef,
or a grid), and the echo sounder ranges to it over its sampled beam, as in sim_node.
"""

from __future__ import annotations

import functools
import heapq
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shark_control import gait, stepper
from shark_control.autopilot import (
    UPDATE_RATE,
    Autopilot,
    Command,
    Gains,
    Limits,
    Setpoint,
    SpeedMap,
    euler_from_quaternion,
)
from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import Vehicle
from shark_sim.sensors import ImuSample, SensorSuite
from shark_sim.terrain import HeightMap, flat_seabed

FloatArray = NDArray[np.float64]

TICK = 0.01  # s: the IMU's period, the loop's step
STEP = 0.001  # s: the integration step, sim_node's default rate_hz of 1 kHz


@dataclass(frozen=True)
class Flight:
    """What a closed-loop run did, sampled every ``TICK``.

    Attributes:
        t: Times (S,), s.
        x: True states (S, 12), NED/FRD.
        seabed: True seabed depth straight below the echo sounder (S,), m.
        commands: (S, 4) frequency (Hz), offset (rad), fin angle (rad), weight target (m) in force.
        estimate: (S, 3) the autopilot's dead-reckoned north and east (m) and its heading (rad).
        legs: (S,) the active path segment's index (0 without a path).

    """

    t: FloatArray
    x: FloatArray
    seabed: FloatArray
    commands: FloatArray
    estimate: FloatArray
    legs: NDArray[np.int64]


def autopilot_limits(params: SharkParameters, speed_map: SpeedMap, max_depth: float) -> Limits:
    """The limits of the robot's actuators and sensors, as the node declares them."""
    return Limits(max_frequency=params.gait.max_frequency, max_offset=params.gait.max_offset,
                  max_fin=params.fin_servo.angle_limit, travel=params.barycenter.travel,
                  max_speed=speed_map.speed(params.gait.max_frequency), max_depth=max_depth,
                  min_altitude=params.altimeter.range_min, max_altitude=params.altimeter.range_max)


def fly(params: SharkParameters, autopilot: Autopilot, schedule: Sequence[tuple[float, Setpoint]],
        duration: float, *, seabed: HeightMap | None = None, initial_depth: float = 5.0, seed: int = 1,
        path: Sequence[tuple[float, float]] = (), update_rate: float = UPDATE_RATE) -> Flight:
    """Fly ``duration`` s from rest at ``initial_depth``, giving each setpoint of ``schedule`` at its time.

    Args:
        params: The robot.
        autopilot: The autopilot, fresh; it is advanced in place.
        schedule: (time s, setpoint) pairs in time order.
        duration: Simulated time, s.
        seabed: The seabed; flat at 20 m when omitted.
        initial_depth: Start depth of the CG, m.
        seed: The sensors' noise seed.
        path: Waypoints (north, east, m) handed to the autopilot at t = 0.
        update_rate: The autopilot's rate, Hz (a whole number of ticks).

    """
    bottom = seabed if seabed is not None else flat_seabed(20.0)
    state = np.zeros(dyn.N_STATE)
    state[2] = initial_depth
    vehicle = Vehicle(params, state=state)
    sensors = SensorSuite(params, seed)
    bank = servo.at_rest(servo.N_BANK)
    lim = servo.bank_limits(params)
    law = gait.law_vector(params.gait, params.joint_servo)
    gait_state = np.zeros(gait.N_GAIT_STATE)
    config = stepper.StepperConfig.from_parameters(params.barycenter)
    weight = stepper.StepperState(position=0.0, velocity=0.0, target=0, mode=stepper.StepperMode.READY)
    steps_per_tick = round(TICK / STEP)
    dt = STEP
    frame_ticks = round(1.0 / (params.joint_servo.update_rate * TICK))
    depth_ticks = round(1.0 / (params.depth_sensor.rate * TICK))
    range_ticks = round(1.0 / (params.altimeter.rate * TICK))
    pilot_ticks = round(1.0 / (update_rate * TICK))
    weight_ticks = round(1.0 / (params.barycenter.update_rate * TICK))
    sonar = params.altimeter
    pending: list[tuple[float, int]] = []  # (release time s, order): a heap
    deliveries: dict[int, Callable[[], None]] = {}
    order = itertools.count()

    def later(release: float, deliver: Callable[[], None]) -> None:
        key = next(order)
        deliveries[key] = deliver
        heapq.heappush(pending, (release, key))

    if path:
        autopilot.set_path(path)
    upcoming = list(schedule)
    command = Command(0.0, 0.0, 0.0, 0.0)
    n = round(duration / TICK)
    t_out = np.arange(n + 1, dtype=np.float64) * TICK
    x_out = np.empty((n + 1, dyn.N_STATE))
    seabed_out = np.empty(n + 1)
    commands_out = np.empty((n + 1, 4))
    estimate_out = np.empty((n + 1, 3))
    legs_out = np.empty(n + 1, dtype=np.int64)
    for k in range(n + 1):
        t = k * TICK
        x = vehicle.state
        probe = x[:3] + dyn.R_zyx(x[3], x[4], x[5]) @ np.array([sonar.x, 0.0, sonar.z])
        x_out[k] = x
        seabed_out[k] = float(bottom.depth_ned(float(probe[0]), float(probe[1])))
        commands_out[k] = (command.frequency, command.offset, command.fin_angle, command.weight)
        estimate = autopilot.estimate
        estimate_out[k] = (estimate.north, estimate.east, estimate.heading)
        legs_out[k] = autopilot.leg.index
        if k == n:
            break
        # Sensors sample the state at t and report after their latency.
        sample = sensors.imu(x, vehicle.nu_dot(bank, weight.position_m(config)))

        def attitude(sample: ImuSample = sample, t: float = t) -> None:
            phi, theta, psi = euler_from_quaternion(*(float(v) for v in sample.orientation))
            rate = sample.angular_rate  # FLU: q and r of FRD are its -y and -z
            autopilot.on_attitude(t, phi, theta, psi, -float(rate[1]), -float(rate[2]))
        later(t + params.imu.latency, attitude)
        if k % depth_ticks == 0:
            depth = sensors.depth_from_pressure(sensors.pressure(x))
            later(t + params.depth_sensor.latency, functools.partial(autopilot.on_depth, t, depth))
        if k % range_ticks == 0:
            distance = sensors.altitude(x, bottom)
            later(t + sonar.latency, functools.partial(autopilot.on_range, t, distance))
        while pending and pending[0][0] <= t + 1e-9:
            deliveries.pop(heapq.heappop(pending)[1])()
        while upcoming and upcoming[0][0] <= t + 1e-9:
            reason = autopilot.set_setpoint(upcoming.pop(0)[1])
            if reason is not None:
                msg = f'setpoint refused: {reason}'
                raise ValueError(msg)
        if k % pilot_ticks == 0:
            command = autopilot.update(t)
            if weight.mode is stepper.StepperMode.READY:
                weight = stepper.with_target(weight, config, command.weight)
        if k % frame_ticks == 0:
            gait_state, kin_next = gait.gait_update(gait_state, np.array([command.frequency, command.offset, 1.0]),
                                                    law, frame_ticks * TICK)
            bank = servo.with_setpoint(bank, servo.TAIL, kin_next[:3], kin_next[3:6])
            bank = servo.with_setpoint(bank, servo.FINS, np.full(2, command.fin_angle), np.zeros(2))
        if k % weight_ticks == 0:
            weight = stepper.update(weight, config, weight_ticks * TICK)
        taken = vehicle.advance(bank, lim, weight.position_m(config), dt, steps_per_tick)
        if taken < steps_per_tick:
            msg = f'the state diverged at t = {t:.2f} s'
            raise RuntimeError(msg)
    return Flight(t_out, x_out, seabed_out, commands_out, estimate_out, legs_out)


def default_autopilot(params: SharkParameters, speed_map: SpeedMap, gains: Gains | None = None,
                      max_depth: float = 100.0) -> Autopilot:
    """An autopilot with the node's default gains and the robot's limits."""
    return Autopilot(gains or Gains(), autopilot_limits(params, speed_map, max_depth), speed_map)


def rms(values: FloatArray) -> float:
    """Root mean square."""
    return float(math.sqrt(np.mean(np.square(values))))
