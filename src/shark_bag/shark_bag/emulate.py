"""Emulator bags without the node graph: a commanded run, simulated in batch, written as the graph records it.

The controllers are replayed as their nodes run them (the gait law once per servo
frame, the barycenter stepper with its homing, each command applied at the first
tick at or after its stamp), the vehicle by the batch's driven replay
(:func:`shark_sim.batch.simulate_driven`, the simulator node's step order), the
sensors by :class:`shark_sim.sensors.SensorSuite` with its noise, and every message
is the simulator's own bytes (:mod:`shark_sim.outputs`). Stamps are sim time from 0,
as in a free run; each sensor message is logged after its part's latency.

The identification tests build their bags here; a bag of the real graph comes from
``shark-launch --free-run --excite --record BAG``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shark_bag.bag import create_bag, qos_dict
from shark_control import gait, stepper
from shark_description.joints import FIN_JOINTS, TAIL_JOINTS
from shark_description.parameters import SharkParameters
from shark_sim import servo
from shark_sim.batch import Drive, simulate_driven
from shark_sim.excitation import Leg
from shark_sim.model.vehicle import DofSet, pack
from shark_sim.outputs import Odometry, SensorMessages
from shark_sim.sensors import SensorSuite
from shark_types import ros2_msgdef, type_hash
from shark_types.wire import Template

FloatArray = NDArray[np.float64]
_NS = 1_000_000_000
ODOM_RATE = 50.0  # Hz, the simulator's joint_state_rate in config/shark.yaml


@dataclass(frozen=True)
class Command:
    """A gait and weight command stamped ``t`` (s): Hz, rad, rad, on/off, m."""

    t: float
    frequency: float
    offset: float
    fin: float
    enable: bool
    weight: float


def schedule(legs: Sequence[Leg], start: float) -> list[Command]:
    """The commands of ``legs`` run back to back from ``start`` s, then the gait off at the end."""
    out = []
    t = start
    for leg in legs:
        out.append(Command(t, leg.frequency, math.radians(leg.offset_deg), math.radians(leg.fin_deg), True,
                           leg.weight))
        t += leg.duration
    out.append(Command(t, 0.0, 0.0, 0.0, False, 0.0))
    return out


def _ticks(rate: float, duration: float) -> FloatArray:
    """A controller's tick times on sim time: one period after 0, then every period, up to ``duration``."""
    return np.arange(1, math.floor(duration * rate + 1e-9) + 1, dtype=np.float64) / rate


def gait_setpoints(params: SharkParameters, commands: Sequence[Command], duration: float
                   ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The gait node's setpoints: tail times (K,) and positions and rates (K, 6), fin times (F,) and (F, 4).

    The tail's at the joint servos' frame rate, the fins' at the fin servos', as the
    gait node's two timers send them.
    """
    rate = params.joint_servo.update_rate
    law = gait.law_vector(params.gait, params.joint_servo)
    state = np.zeros(gait.N_GAIT_STATE)
    command = np.zeros(gait.N_GAIT_COMMAND)
    times = _ticks(rate, duration)
    tail = np.empty((len(times), 6))
    kin = np.empty(gait.N_KIN)
    k = 0
    for i, t in enumerate(times):
        while k < len(commands) and commands[k].t <= t + 1e-9:
            c = commands[k]
            command = np.array([c.frequency, c.offset, 1.0 if c.enable else 0.0])
            k += 1
        gait.gait_update_into(state, command, law, 1.0 / rate, kin)
        tail[i] = kin[:6]
    fin_times = _ticks(params.fin_servo.update_rate, duration)
    fins = np.zeros((len(fin_times), 4))
    fin, k = 0.0, 0
    for i, t in enumerate(fin_times):
        while k < len(commands) and commands[k].t <= t + 1e-9:
            fin = commands[k].fin
            k += 1
        fins[i, :2] = fin
    return times, tail, fin_times, fins


def barycenter_states(params: SharkParameters, commands: Sequence[Command], duration: float
                      ) -> tuple[FloatArray, FloatArray]:
    """The barycenter node's weight positions (homing first) at its ticks: times (W,), positions (W,), m."""
    rate = params.barycenter.update_rate
    config = stepper.StepperConfig.from_parameters(params.barycenter)
    state = stepper.power_up(config)
    after_homing: float | None = None
    times = _ticks(rate, duration)
    positions = np.empty(len(times))
    k = 0
    for i, t in enumerate(times):
        while k < len(commands) and commands[k].t <= t + 1e-9:
            if state.mode is stepper.StepperMode.HOMING:
                after_homing = commands[k].weight
            else:
                state = stepper.with_target(state, config, commands[k].weight)
            k += 1
        homing = state.mode is stepper.StepperMode.HOMING
        state = stepper.update(state, config, 1.0 / rate)
        if homing and state.mode is stepper.StepperMode.READY and after_homing is not None:
            state = stepper.with_target(state, config, after_homing)
        positions[i] = state.position_m(config)
    return times, positions


def drive(params: SharkParameters, commands: Sequence[Command], duration: float, dt: float,
          initial_depth: float) -> Drive:
    """The commanded run from rest, level at ``initial_depth`` m, as the batch's driven replay takes it."""
    t_tail, tail, t_fins, fins = gait_setpoints(params, commands, duration)
    t_weight, weights = barycenter_states(params, commands, duration)
    state = np.zeros(12)
    state[2] = initial_depth
    return Drive(initial_state=state, initial_servos=servo.at_rest(servo.N_BANK), initial_weight=0.0,
                 tail_steps=np.round(t_tail / dt).astype(np.int64), tail_setpoints=tail,
                 fin_steps=np.round(t_fins / dt).astype(np.int64), fin_setpoints=fins,
                 weight_steps=np.round(t_weight / dt).astype(np.int64), weights=weights,
                 steps=round(duration / dt), dofs=DofSet.FULL)


def _joint_state(names: tuple[str, ...]) -> tuple[Template, object]:
    template = Template('sensor_msgs/msg/JointState', {'name': list(names), 'position': np.zeros(len(names)),
                                                        'velocity': np.zeros(len(names))})
    return template, template.writer(['position', 'velocity'])


def write_bag(folder: Path, params: SharkParameters, legs: Sequence[Leg], *, seed: int = 1,
              start_delay: float = 3.0, initial_depth: float = 10.0, seabed_depth: float = 20.0,
              dt: float = 1e-3) -> Path:
    """Simulate ``legs`` with ``params`` and write the bag the recorded graph would give, into ``folder``."""
    commands = schedule(legs, start_delay)
    duration = commands[-1].t
    run = drive(params, commands, duration, dt, initial_depth)
    imu_period = 1.0 / params.imu.rate
    runs = simulate_driven(pack(params)[None], servo.bank_limits(params)[None], [run], dt, imu_period,
                           np.array([params.imu.x, 0.0, params.imu.z]))
    x, nu_dot, t = runs.x[0], runs.nu_dot[0], runs.t
    sensors = SensorSuite(params, seed)
    sensor_messages = SensorMessages(params, sensors)
    odometry = Odometry()
    messages: list[tuple[int, str, bytes, int]] = []  # (log ns, topic, data, stamp ns)

    def add(topic: str, stamp: float, data: bytes, latency: float = 0.0) -> None:
        ns = round(stamp * _NS)
        messages.append((ns + round(latency * _NS), topic, data, ns))

    every = {rate: round(1.0 / (rate * imu_period)) for rate in (ODOM_RATE, params.depth_sensor.rate,
                                                                   params.altimeter.rate)}
    for k in range(len(t)):
        ns = round(t[k] * _NS)
        imu, _ = sensor_messages.imu(ns, sensors.imu(x[k], nu_dot[k]))
        add('/imu/data', t[k], imu, params.imu.latency)
        if k % every[ODOM_RATE] == 0:
            add('/odom', t[k], odometry.message(ns, odometry.numbers(x[k])))
        if k % every[params.depth_sensor.rate] == 0:
            pressure = sensors.pressure(x[k])
            fluid, _ = sensor_messages.depth(ns, pressure, sensors.depth_from_pressure(pressure))
            add('/depth/pressure', t[k], fluid, params.depth_sensor.latency)
        if k % every[params.altimeter.rate] == 0:
            add('/altimeter/range', t[k], sensor_messages.range(ns, sensors.altitude(x[k], seabed_depth)),
                params.altimeter.latency)
    tail_template, tail_values = _joint_state(TAIL_JOINTS)
    fin_template, fin_values = _joint_state(FIN_JOINTS)
    for step, setpoint in zip(run.tail_steps, run.tail_setpoints, strict=True):
        tail_template.stamp(round(step * dt * _NS))
        tail_values(setpoint)  # type: ignore[operator]
        add('/tail/setpoint', step * dt, tail_template.payload())
    for step, fin in zip(run.fin_steps, run.fin_setpoints, strict=True):
        fin_template.stamp(round(step * dt * _NS))
        fin_values(fin)  # type: ignore[operator]
        add('/fins/setpoint', step * dt, fin_template.payload())
    weight = Template('shark_interfaces/msg/BarycenterState', {'homed': True})
    weight_value = weight.writer(['position'])
    for step, position in zip(run.weight_steps, run.weights, strict=True):
        weight.stamp(round(step * dt * _NS))
        weight_value([position])
        add('/barycenter/state', step * dt, weight.payload())
    command = Template('shark_interfaces/msg/GaitCommand', {})
    command_values = command.writer(['frequency', 'offset', 'pectoral_fin_angle'])
    command_enable = command.writer(['enable'])
    for c in commands:
        command.stamp(round(c.t * _NS))
        command_values([c.frequency, c.offset, c.fin])
        command_enable([c.enable])
        add('/gait/command', c.t, command.payload())

    types = {'/imu/data': 'sensor_msgs/msg/Imu', '/odom': 'nav_msgs/msg/Odometry',
             '/depth/pressure': 'sensor_msgs/msg/FluidPressure', '/altimeter/range': 'sensor_msgs/msg/Range',
             '/tail/setpoint': 'sensor_msgs/msg/JointState', '/fins/setpoint': 'sensor_msgs/msg/JointState',
             '/barycenter/state': 'shark_interfaces/msg/BarycenterState',
             '/gait/command': 'shark_interfaces/msg/GaitCommand'}
    sensor_qos = [qos_dict(False, False, 5)]
    writer = create_bag(folder)
    records = {}
    for topic, typename in types.items():
        reliable = topic not in ('/imu/data', '/depth/pressure', '/altimeter/range')
        # The commands' QoS as shark_control.commands has it (reliable, transient local, ten deep); importing
        # it would load a DDS backend into this offline tool.
        qos = [qos_dict(True, True, 10)] if topic == '/gait/command' else (
            [qos_dict(True, False, 10)] if reliable else sensor_qos)
        records[topic] = writer.add_topic(topic, typename, ros2_msgdef(typename), type_hash(typename), qos)
    for log_ns, topic, data, stamp_ns in sorted(messages, key=lambda m: (m[0], m[1])):
        writer.write(records[topic], data, log_ns, stamp_ns)
    writer.close()
    return folder
