"""shark-identify: coefficients of the model from recorded runs, by output-error least squares.

Each bag's recorded inputs (the tail and fin setpoints the simulator received and
the barycenter weight's state) drive the batch simulator
(:func:`shark_sim.batch.simulate_driven`, the simulator node's step order) from
the bag's initial state; scipy's ``least_squares`` moves the chosen coefficients
until the simulated outputs match what the bag measured: ground-truth odometry, or
with ``--from-sensors`` the IMU (angular rate, specific force, fused attitude), the
depth meter and the altimeter alone.

Each residual is divided by the channel's measurement noise: the sensors' from the
parameter set (the noise the sensor models draw), ground truth's from
:data:`ODOM_SIGMA`. Sensor channels with a bias are compared after fitting it per
channel and run: a constant for depth, altitude and heading, a cubic in time for the
gyro and accelerometer, whose biases random-walk (:data:`DRIFT_DEGREE`); from the
sensors each run's initial roll and pitch are fitted too. The covariance of the
estimates is Newey-West's sandwich around the Jacobian at the optimum
(:func:`covariance`: correlated residuals widen it), never below ``(J^T J)^-1`` (what
the stated noise allows); the 95 % interval is +-1.96 standard deviations. A
coefficient whose interval is wider than ``--identifiable-within`` of its value, or
whose estimate correlates beyond ``--max-correlation`` with another's, is reported as
not identifiable from these runs, with the maneuver that would excite it.

Coefficients are named as ``config/shark.yaml`` spells them (``damping.N_r``,
``tail.link_length``, ``pectoral_fins.lift_slope``, ``joint_servo.time_constant``).
The fitted values go into a parameter overlay (``--out``) that every tool takes with
``--robot-parameters BASE OVERLAY`` and every node with ``robot_parameters``.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import sys
import time
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from scipy.optimize import least_squares

from shark_bag.columns import decode_columns, header_seconds
from shark_bag.errors import BagError
from shark_description.errors import ParameterError
from shark_description.parameters import (
    PROVENANCE,
    SharkParameters,
    add_robot_parameters_argument,
    load_parameter_files,
)
from shark_description.units import Dimension
from shark_sim import servo
from shark_sim.batch import Drive, DrivenRuns, simulate_driven
from shark_sim.excitation import maneuver_for
from shark_sim.model import dynamics as dyn
from shark_sim.model.vehicle import DofSet, pack
from shark_types import typestore

FloatArray = NDArray[np.float64]
# simulate_driven's signature: (prms, limits, drives, dt, sample_period, accelerometer point) -> runs
Simulator = Callable[[FloatArray, FloatArray, Sequence[Drive], float, float, FloatArray], DrivenRuns]

# Assumed accuracy of ground truth (a motion-capture or DVL-aided navigation class): the emulator's
# odometry is exact, so these only weigh the channels against each other and set the intervals' floor.
ODOM_SIGMA = {'u': 0.01, 'v': 0.01, 'w': 0.01, 'p': math.radians(0.2), 'q': math.radians(0.2),
              'r': math.radians(0.2), 'phi': math.radians(0.2), 'theta': math.radians(0.2),
              'psi': math.radians(0.2), 'z': 0.01}
MAX_SAMPLE_STEPS = 10  # the replay samples its outputs every few steps at most, at every step where stamps need it
RELATIVE_STEP = 1e-4  # finite-difference step of the Jacobian, relative to each coefficient
Z95 = 1.959964  # two-sided 95 % quantile of the normal distribution
_STATE = {'z': 2, 'phi': 3, 'theta': 4, 'psi': 5, 'u': 6, 'v': 7, 'w': 8, 'p': 9, 'q': 10, 'r': 11}
_ANGLES = ('phi', 'theta', 'psi')
_P = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # NED <-> ENU
_Q = np.diag([1.0, -1.0, -1.0])  # FRD <-> FLU


class IdentifyError(ValueError):
    """A bag or a coefficient cannot be used; the message says which and why."""


@dataclass(frozen=True)
class Channel:
    """One measured signal: times from the run's start (s), values (SI), noise, and its fitted bias.

    ``bias`` is the degree of the polynomial in time fitted as the channel's bias
    (0: a constant), -1 for none.
    """

    name: str
    t: FloatArray
    values: FloatArray
    sigma: float
    bias: int = -1


# The gyro's and accelerometer's biases random-walk (imu.*_bias_random_walk): over a run of a minute a
# cubic in time follows them; a constant would leave the drift to bias the estimates.
DRIFT_DEGREE = 3


def bias_fit(channel: Channel, difference: FloatArray) -> FloatArray:
    """The least-squares polynomial of the channel's bias degree through ``difference`` (zeros for none)."""
    if channel.bias < 0:
        return np.zeros_like(difference)
    span = max(float(channel.t[-1] - channel.t[0]), 1e-9)
    tau = 2.0 * (channel.t - channel.t[0]) / span - 1.0
    basis = np.polynomial.legendre.legvander(tau, channel.bias)
    finite = np.isfinite(difference)
    coefficients = np.linalg.lstsq(basis[finite], difference[finite], rcond=None)[0]
    out: FloatArray = basis @ coefficients
    return out


@dataclass(frozen=True)
class Recording:
    """What one bag gives the fit: the replay's inputs and the measured channels."""

    bag: Path
    drive: Drive
    channels: tuple[Channel, ...]


def _ned_euler(qx: FloatArray, qy: FloatArray, qz: FloatArray, qw: FloatArray) -> FloatArray:
    """NED/FRD Euler angles (N, 3) of ENU<-FLU quaternions, the inverse of the simulator's conversion."""
    rot = np.empty((len(qx), 3, 3))
    rot[:, 0, 0] = 1 - 2 * (qy * qy + qz * qz)
    rot[:, 0, 1] = 2 * (qx * qy - qz * qw)
    rot[:, 0, 2] = 2 * (qx * qz + qy * qw)
    rot[:, 1, 0] = 2 * (qx * qy + qz * qw)
    rot[:, 1, 1] = 1 - 2 * (qx * qx + qz * qz)
    rot[:, 1, 2] = 2 * (qy * qz - qx * qw)
    rot[:, 2, 0] = 2 * (qx * qz - qy * qw)
    rot[:, 2, 1] = 2 * (qy * qz + qx * qw)
    rot[:, 2, 2] = 1 - 2 * (qx * qx + qy * qy)
    ned = _P @ rot @ _Q
    phi = np.arctan2(ned[:, 2, 1], ned[:, 2, 2])
    theta = -np.arcsin(np.clip(ned[:, 2, 0], -1.0, 1.0))
    psi = np.unwrap(np.arctan2(ned[:, 1, 0], ned[:, 0, 0]))
    return np.column_stack([phi, theta, psi])


_STAMP = ('header.stamp.sec', 'header.stamp.nanosec')
_COLUMNS = {
    '/odom': ('nav_msgs/msg/Odometry', (*_STAMP, 'pose.pose.position.x', 'pose.pose.position.y',
                                        'pose.pose.position.z', 'pose.pose.orientation.x', 'pose.pose.orientation.y',
                                        'pose.pose.orientation.z', 'pose.pose.orientation.w', 'twist.twist.linear.x',
                                        'twist.twist.linear.y', 'twist.twist.linear.z', 'twist.twist.angular.x',
                                        'twist.twist.angular.y', 'twist.twist.angular.z')),
    '/imu/data': ('sensor_msgs/msg/Imu', (*_STAMP, 'orientation.x', 'orientation.y', 'orientation.z',
                                          'orientation.w', 'angular_velocity.x', 'angular_velocity.y',
                                          'angular_velocity.z', 'linear_acceleration.x', 'linear_acceleration.y',
                                          'linear_acceleration.z')),
    '/depth/pressure': ('sensor_msgs/msg/FluidPressure', (*_STAMP, 'fluid_pressure')),
    '/altimeter/range': ('sensor_msgs/msg/Range', (*_STAMP, 'range')),
    '/barycenter/state': ('shark_interfaces/msg/BarycenterState', (*_STAMP, 'position')),
}
_JOINT_STATES = ('/tail/setpoint', '/fins/setpoint')  # JointState: sequences, decoded message by message


def read_bag(bag: Path) -> dict[str, dict[str, NDArray[Any]]]:
    """The columns identification uses, per topic; setpoints as ``t``, ``position`` (K, n), ``velocity``."""
    store = typestore()
    raws: dict[str, list[bytes]] = {topic: [] for topic in (*_COLUMNS, *_JOINT_STATES)}
    try:
        with Reader(bag) as reader:
            wanted = [c for c in reader.connections if c.topic in raws]
            for connection, _, raw in reader.messages(connections=wanted):
                raws[connection.topic].append(raw)
        out: dict[str, dict[str, NDArray[Any]]] = {}
        for topic, (typename, paths) in _COLUMNS.items():
            if raws[topic]:
                columns = decode_columns(store, typename, raws[topic], paths)
                out[topic] = {'t': header_seconds(columns), **columns}
        for topic in _JOINT_STATES:
            msgs: list[Any] = [store.deserialize_cdr(raw, 'sensor_msgs/msg/JointState') for raw in raws[topic]]
            if msgs:
                out[topic] = {'t': np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs]),
                              'position': np.array([np.asarray(m.position, dtype=np.float64) for m in msgs]),
                              'velocity': np.array([np.asarray(m.velocity, dtype=np.float64)
                                                    if len(m.velocity) else np.zeros(len(m.position))
                                                    for m in msgs])}
    except Exception as err:  # rosbags raises its own error kinds for unreadable bags
        raise BagError(f'{bag}: cannot read the bag: {err}') from err
    return out


def _steps(t: FloatArray, t0: float, dt: float) -> NDArray[np.int64]:
    """The step at which an input stamped ``t`` acts (inputs from before the start act at step 0)."""
    return np.maximum(np.round((t - t0) / dt), 0).astype(np.int64)


def recording(bag: Path, params: SharkParameters, from_sensors: bool, dt: float) -> Recording:
    """Inputs and measured channels of one bag.

    Ground truth: the replay starts from the first odometry message's state. From
    the sensors alone: at the first IMU sample, at rest (the bag must start before
    the gait does, as ``shark-launch --excite`` records), level as the fused attitude
    of the first 0.1 s says, at the depth of the first pressure reading.

    Raises:
        IdentifyError: a topic the fit needs is missing.

    """
    data = read_bag(bag)
    for topic in _JOINT_STATES:
        if topic not in data:
            raise IdentifyError(f'{bag}: no {topic}; the replay needs the setpoints the simulator received')
    needed = ('/imu/data', '/depth/pressure') if from_sensors else ('/odom',)
    for topic in needed:
        if topic not in data or len(data[topic]['t']) < 10:
            raise IdentifyError(f'{bag}: needs {topic} to fit {"the sensors" if from_sensors else "ground truth"}')
    state = np.zeros(dyn.N_STATE)
    channels: list[Channel] = []
    if not from_sensors:
        odom = data['/odom']
        t0 = float(odom['t'][0])
        t = odom['t'] - t0
        position = np.column_stack([odom[f'pose.pose.position.{a}'] for a in 'xyz']) @ _P.T
        euler = _ned_euler(*(odom[f'pose.pose.orientation.{a}'] for a in 'xyzw'))
        linear = np.column_stack([odom[f'twist.twist.linear.{a}'] for a in 'xyz']) @ _Q
        angular = np.column_stack([odom[f'twist.twist.angular.{a}'] for a in 'xyz']) @ _Q
        state = np.concatenate([position[0], euler[0], linear[0], angular[0]])
        series = {'z': position[:, 2], 'phi': euler[:, 0], 'theta': euler[:, 1], 'psi': euler[:, 2],
                  'u': linear[:, 0], 'v': linear[:, 1], 'w': linear[:, 2],
                  'p': angular[:, 0], 'q': angular[:, 1], 'r': angular[:, 2]}
        channels = [Channel(name, t, values, ODOM_SIGMA[name]) for name, values in series.items()]
    else:
        imu = data['/imu/data']
        t0 = float(imu['t'][0])
        t = imu['t'] - t0
        euler = _ned_euler(*(imu[f'orientation.{a}'] for a in 'xyzw'))
        rate = np.column_stack([imu[f'angular_velocity.{a}'] for a in 'xyz']) @ _Q
        force = np.column_stack([imu[f'linear_acceleration.{a}'] for a in 'xyz']) @ _Q
        first = t < 0.1 + 1e-9
        spec = params.imu
        bandwidth = spec.rate / 2.0
        gyro = math.sqrt(spec.gyro_noise_density**2 * bandwidth + spec.gyro_resolution**2 / 12.0)
        accel = math.sqrt(spec.accel_noise_density**2 * bandwidth + spec.accel_resolution**2 / 12.0)
        channels += [Channel(f'gyro_{a}', t, rate[:, i], gyro, DRIFT_DEGREE) for i, a in enumerate('pqr')]
        channels += [Channel(f'accel_{a}', t, force[:, i], accel, DRIFT_DEGREE) for i, a in enumerate('xyz')]
        # The heading's origin is the first (noisy) fused sample: its offset is fitted like a bias.
        channels += [Channel(name, t, euler[:, i], max(spec.orientation_noise, 1e-4), 0 if name == 'psi' else -1)
                     for i, name in enumerate(_ANGLES)]
        pressure = data['/depth/pressure']
        depth = params.environment.depth_from_pressure(pressure['fluid_pressure'])
        sensor = params.depth_sensor
        depth_sigma = math.sqrt(sensor.noise**2 + sensor.resolution**2 / 12.0) / (
            params.environment.rho * params.environment.g)
        channels.append(Channel('depth', pressure['t'] - t0, depth, max(depth_sigma, 1e-4), 0))
        if '/altimeter/range' in data:
            echo = data['/altimeter/range']
            valid = np.isfinite(echo['range'])
            if np.count_nonzero(valid) > 10:
                sonar = params.altimeter
                spread = sonar.noise_fraction * float(np.mean(echo['range'][valid]))
                channels.append(Channel('altitude', echo['t'][valid] - t0, echo['range'][valid],
                                        max(math.hypot(spread, sonar.resolution / math.sqrt(12.0)), 1e-3), 0))
        state[2] = float(depth[0])
        state[3:6] = np.mean(euler[first], axis=0)
    end = max(float(c.t[-1]) for c in channels)
    tail, fins = data['/tail/setpoint'], data['/fins/setpoint']
    weight = data.get('/barycenter/state')
    if weight is not None:
        before = weight['t'] <= t0 + 1e-9
        initial_weight = float(weight['position'][before][-1]) if np.any(before) else 0.0
        weight_steps, weights = _steps(weight['t'], t0, dt), weight['position'].astype(np.float64)
    else:
        initial_weight, weight_steps, weights = 0.0, np.zeros(0, dtype=np.int64), np.zeros(0)
    run = Drive(initial_state=state, initial_servos=servo.at_rest(servo.N_BANK), initial_weight=initial_weight,
                tail_steps=_steps(tail['t'], t0, dt),
                tail_setpoints=np.hstack([tail['position'], tail['velocity']]),
                fin_steps=_steps(fins['t'], t0, dt), fin_setpoints=np.hstack([fins['position'], fins['velocity']]),
                weight_steps=weight_steps, weights=weights, steps=round(end / dt), dofs=DofSet.FULL)
    return Recording(bag, run, tuple(channels))


def predicted(channel: Channel, runs: DrivenRuns, row: int, params: SharkParameters) -> FloatArray:
    """The model's value of ``channel`` at its stamps, from row ``row`` of ``runs``."""
    x = runs.x[row]
    name = channel.name
    if name in _STATE:
        series = x[:, _STATE[name]]
    elif name.startswith('gyro_'):
        series = x[:, _STATE[name[-1]]]
    elif name.startswith('accel_'):
        series = runs.specific_force[row][:, 'xyz'.index(name[-1])]
    else:  # depth of the depth sensor, or minus that of the altimeter (the seabed's depth is a fitted bias)
        part = params.depth_sensor if name == 'depth' else params.altimeter
        # z of the body point (x_s, 0, z_s) in NED: the third row of R_zyx (Fossen 2.18) applied to it.
        point = x[:, 2] - np.sin(x[:, 4]) * part.x + np.cos(x[:, 4]) * np.cos(x[:, 3]) * part.z
        series = point if name == 'depth' else -point
    out: FloatArray = np.interp(channel.t, runs.t, series)
    return out


@dataclass(frozen=True)
class Coefficient:
    """A fitted entry of the parameter set: its dotted name, group and field, and its SI unit."""

    name: str
    group: str
    field: str
    unit: str
    low: float
    high: float


def coefficient(name: str) -> Coefficient:
    """The parameter-set entry called ``name`` (``group.field``), checked to be a scalar.

    Raises:
        IdentifyError: no such entry, or a list (a tuple field) that cannot be fitted as one number.

    """
    group, _, field_name = name.partition('.')
    groups = {f.name: f for f in dataclasses.fields(SharkParameters)}
    if group not in groups or not field_name:
        raise IdentifyError(f'--fit {name}: no such parameter group; expected one of {sorted(groups)}')
    cls = typing.get_type_hints(SharkParameters)[group]
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if field_name not in fields:
        raise IdentifyError(f'--fit {name}: {group} has no {field_name!r}; it has {sorted(fields)}')
    meta = fields[field_name].metadata
    if meta['size']:
        raise IdentifyError(f'--fit {name}: a list of {meta["size"]} values; only single coefficients are fitted')
    dimension: Dimension = meta['dimension']
    return Coefficient(name, group, field_name, dimension.value, float(meta['low']), float(meta['high']))


def with_values(params: SharkParameters, coefficients: Sequence[Coefficient], values: FloatArray) -> SharkParameters:
    """``params`` with each coefficient set to its value."""
    for c, value in zip(coefficients, values, strict=True):
        group = getattr(params, c.group)
        params = dataclasses.replace(params, **{c.group: dataclasses.replace(group, **{c.field: float(value)})})
    return params


@dataclass
class Problem:
    """The residual of a set of recordings as a function of the coefficients scaled by their start values."""

    base: SharkParameters
    coefficients: tuple[Coefficient, ...]
    recordings: tuple[Recording, ...]
    dt: float
    simulate: Simulator = simulate_driven
    # Also fit each run's initial roll and pitch (rad, added to the recorded ones): from the sensors the
    # start attitude is a noisy fused sample, and its error would otherwise bias the pitch coefficients.
    fit_initial_attitude: bool = False
    evaluations: int = 0

    @property
    def sample_period(self) -> float:
        """The replay's output interval, s: the most steps that still put a sample on every stamp.

        A free-running simulator publishes on the 1 ms grid but not always on the same
        phase of it (the first odometry at 1 ms, the rest on 20 ms, ...), so the
        interval is the largest common divisor, in steps, of every stamp's offset from
        the start, at most :data:`MAX_SAMPLE_STEPS` steps.
        """
        offsets = [np.round(c.t / self.dt).astype(np.int64) for r in self.recordings for c in r.channels]
        steps = int(np.gcd.reduce(np.concatenate([[MAX_SAMPLE_STEPS], *offsets])))
        return max(steps, 1) * self.dt

    @property
    def imu_point(self) -> FloatArray:
        return np.array([self.base.imu.x, 0.0, self.base.imu.z])

    @property
    def start(self) -> FloatArray:
        return np.array([getattr(getattr(self.base, c.group), c.field) for c in self.coefficients])

    @property
    def initial_theta(self) -> FloatArray:
        """The start: every coefficient at its base value (1 when scaled), attitude corrections 0."""
        nuisance = 2 * len(self.recordings) if self.fit_initial_attitude else 0
        return np.concatenate([np.ones(len(self.coefficients)), np.zeros(nuisance)])

    def parameters(self, theta: FloatArray) -> SharkParameters:
        return with_values(self.base, self.coefficients, theta[:len(self.coefficients)] * self.start)

    def drive(self, theta: FloatArray, j: int) -> Drive:
        drive = self.recordings[j].drive
        if not self.fit_initial_attitude:
            return drive
        state = drive.initial_state.copy()
        state[3:5] += theta[len(self.coefficients) + 2 * j:len(self.coefficients) + 2 * j + 2]
        return dataclasses.replace(drive, initial_state=state)

    def run(self, thetas: FloatArray) -> list[list[FloatArray]]:
        """Normalized residuals (per row of ``thetas``, per recording, all channels concatenated)."""
        sets = [self.parameters(theta) for theta in thetas]
        drives = [self.drive(theta, j) for theta in thetas for j in range(len(self.recordings))]
        prms = np.stack([pack(p) for p in sets for _ in self.recordings])
        limits = np.stack([servo.bank_limits(p) for p in sets for _ in self.recordings])
        runs = self.simulate(prms, limits, drives, self.dt, self.sample_period, self.imu_point)
        self.evaluations += len(thetas)
        out = []
        for i, params in enumerate(sets):
            rows = []
            for j, rec in enumerate(self.recordings):
                rows.append(np.concatenate([self._residual(c, predicted(c, runs, i * len(self.recordings) + j,
                                                                        params)) for c in rec.channels]))
            out.append(rows)
        return out

    @staticmethod
    def _residual(channel: Channel, model: FloatArray) -> FloatArray:
        diff = model - channel.values
        if channel.name in _ANGLES:
            diff = (diff + math.pi) % (2 * math.pi) - math.pi
        normalized = diff / channel.sigma - bias_fit(channel, diff / channel.sigma)
        # A replay that diverged has NaN samples: a large finite residual steers the solver away.
        return np.nan_to_num(normalized, nan=1e6, posinf=1e6, neginf=-1e6)

    def residual(self, theta: FloatArray) -> FloatArray:
        return np.concatenate(self.run(theta[None])[0])

    def jacobian(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Residual and forward-difference Jacobian at ``theta``, all rows in one batch."""
        steps = RELATIVE_STEP * np.maximum(np.abs(theta), 1e-3)
        thetas = np.vstack([theta, theta + np.diag(steps)])
        rows = [np.concatenate(r) for r in self.run(thetas)]
        jac = np.column_stack([(rows[k + 1] - rows[0]) / steps[k] for k in range(len(theta))])
        return rows[0], jac


@dataclass(frozen=True)
class Estimate:
    """One coefficient's fit: start, estimate, standard deviation and 95 % interval (SI), and its verdict."""

    name: str
    unit: str
    start: float
    value: float
    std: float
    low: float
    high: float
    identifiable: bool
    reason: str


@dataclass(frozen=True)
class Fit:
    """The outcome of a fit."""

    estimates: tuple[Estimate, ...]
    correlation: FloatArray
    singular_values: FloatArray
    chi2_reduced: float
    residual_rms: dict[str, dict[str, float]]  # per bag, per channel: RMS in the channel's units
    start_rms: dict[str, dict[str, float]]
    samples: int
    iterations: int
    converged: bool
    message: str
    parameters: SharkParameters
    theta: FloatArray  # the optimum as the problem scales it (coefficients, then any attitude corrections)

    def warnings(self) -> list[str]:
        return [f'{e.name} is not identifiable from these runs ({e.reason}); {maneuver_for(e.name)} would '
                f'excite it' for e in self.estimates if not e.identifiable]


def _rms(problem: Problem, theta: FloatArray) -> dict[str, dict[str, float]]:
    """RMS of each channel's residual, in its own units (bias removed where one is fitted)."""
    rows = problem.run(theta[None])[0]
    out = {}
    for rec, row in zip(problem.recordings, rows, strict=True):
        k = 0
        per = {}
        for c in rec.channels:
            part = row[k:k + len(c.t)]
            per[c.name] = float(np.sqrt(np.mean(part**2)) * c.sigma)
            k += len(c.t)
        out[rec.bag.name] = per
    return out


CORRELATION_TIME = 5.0  # s: residuals closer than this in time are taken as correlated (Newey-West bandwidth)


def covariance(problem: Problem, residual: FloatArray, jac: FloatArray,
               correlation_time: float = CORRELATION_TIME) -> FloatArray:
    """Covariance of the scaled estimates: Newey-West's sandwich, with the stated noise as its floor.

    Sensor errors are not white (a bias that random-walks, quantization, attitude
    fusion) and a model never fits a real robot exactly, so neighbouring residuals
    correlate and (J^T J)^-1 alone is overconfident. The sandwich A^-1 B A^-1, with
    A = J^T J and B the Bartlett-weighted autocovariance of each channel's scores
    J_t r_t up to ``correlation_time``, takes that in (Newey and West, Econometrica
    55, 1987). Where the residuals are smaller than the stated noise (reduced
    chi-square c < 1; noise-free ground truth gives c of about 0), the missing
    (1 - c) A is added to B: the stated noise bounds what the data can tell, and an
    exact fit then gets the white-noise covariance A^-1 rather than one built from
    rounding errors.
    """
    a_inv = np.linalg.pinv(jac.T @ jac)
    n, p = jac.shape
    b = np.zeros((p, p))
    k = 0
    for rec in problem.recordings:
        for c in rec.channels:
            count = len(c.t)
            scores = jac[k:k + count] * residual[k:k + count, None]
            k += count
            period = float(np.median(np.diff(c.t))) if count > 1 else 1.0
            lags = min(count - 1, round(correlation_time / period))
            b += scores.T @ scores
            for lag in range(1, lags + 1):
                gamma = scores[:-lag].T @ scores[lag:]
                b += (1.0 - lag / (lags + 1)) * (gamma + gamma.T)
    chi2 = float(residual @ residual) / max(n - p, 1)
    b += max(0.0, 1.0 - chi2) * (jac.T @ jac)
    out: FloatArray = a_inv @ b @ a_inv
    return out


def fit(problem: Problem, identifiable_within: float = 0.1, max_correlation: float = 0.95,
        max_iterations: int = 30) -> Fit:
    """Minimize the normalized output error over the coefficients; intervals from the Jacobian at the optimum."""
    start = problem.start
    if np.any(start == 0.0):
        zero = [c.name for c, s in zip(problem.coefficients, start, strict=True) if s == 0.0]
        raise IdentifyError(f'--fit {", ".join(zero)}: a start value of 0 gives no scale to fit around')
    lows, highs = [], []
    for c, s in zip(problem.coefficients, start, strict=True):
        low, high = sorted((c.low / s, c.high / s))
        # Within the loader's range and a factor of four either way: far beyond, the replay stops meaning much.
        lows.append(max(low, 0.25))
        highs.append(min(high, 4.0))
    initial = problem.initial_theta
    attitude = math.radians(5.0)  # the recorded start attitude is off by far less than this
    lows += [-attitude] * (len(initial) - len(start))
    highs += [attitude] * (len(initial) - len(start))
    cache: dict[bytes, tuple[FloatArray, FloatArray]] = {}

    def both(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        key = theta.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.jacobian(theta)
        return cache[key]

    start_rms = _rms(problem, initial)
    result = least_squares(lambda th: both(th)[0], initial, jac=lambda th: both(th)[1],
                           bounds=(np.array(lows), np.array(highs)), method='trf', x_scale='jac',
                           max_nfev=max_iterations, xtol=1e-10, ftol=1e-10, gtol=1e-10)
    theta = result.x
    residual, jac = both(theta)
    n, p = jac.shape
    chi2 = float(residual @ residual) / max(n - p, 1)
    cov = covariance(problem, residual, jac)
    p = len(start)  # the coefficients; the attitude corrections after them are nuisance parameters
    cov = cov[:p, :p]
    std_theta = np.sqrt(np.maximum(np.diag(cov), 0.0))
    scale = np.outer(std_theta, std_theta)
    correlation = np.divide(cov, scale, out=np.zeros_like(cov), where=scale > 0)
    columns = jac[:, :p] / np.maximum(np.linalg.norm(jac[:, :p], axis=0), 1e-300)
    singular = np.linalg.svd(columns, compute_uv=False)
    estimates = []
    for k, c in enumerate(problem.coefficients):
        value = float(theta[k] * start[k])
        std = float(std_theta[k] * abs(start[k]))
        width = Z95 * std / abs(value) if value else math.inf
        others = [(abs(correlation[k, j]), problem.coefficients[j].name) for j in range(p) if j != k]
        worst = max(others, default=(0.0, ''))
        reasons = []
        if width > identifiable_within:
            reasons.append(f'its 95 % interval is +-{100 * width:.0f} % of the value')
        if worst[0] > max_correlation:
            reasons.append(f'correlation {worst[0]:.3f} with {worst[1]}')
        estimates.append(Estimate(c.name, c.unit, float(start[k]), value, std, value - Z95 * std, value + Z95 * std,
                                  not reasons, '; '.join(reasons)))
    return Fit(estimates=tuple(estimates), correlation=correlation, singular_values=singular, chi2_reduced=chi2,
               residual_rms=_rms(problem, theta), start_rms=start_rms, samples=n, iterations=int(result.nfev),
               converged=bool(result.success), message=str(result.message),
               parameters=problem.parameters(theta), theta=theta)


def overlay_document(result: Fit, bags: Sequence[Path], from_sensors: bool) -> dict[str, Any]:
    """The overlay: each identifiable estimate as a parameter entry, and the fit's provenance."""
    date = datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds')
    names = ', '.join(b.name for b in bags)
    document: dict[str, Any] = {PROVENANCE: {
        'tool': 'shark-identify', 'date': date, 'bags': [str(b) for b in bags],
        'outputs': 'sensors (IMU, depth, altimeter)' if from_sensors else 'ground-truth odometry',
        'fit': {'converged': result.converged, 'evaluations': result.iterations, 'samples': result.samples,
                'chi2_reduced': result.chi2_reduced, 'residual_rms': result.residual_rms},
        'estimates': {e.name: {'value': e.value, 'ci95': [e.low, e.high], 'start': e.start, 'unit': e.unit,
                               'identifiable': e.identifiable, **({'reason': e.reason} if e.reason else {})}
                      for e in result.estimates},
        'correlation': {'names': [e.name for e in result.estimates],
                        'matrix': [[round(float(v), 6) for v in row] for row in result.correlation]},
        'warnings': result.warnings(),
    }}
    for e in result.estimates:
        if not e.identifiable:
            continue
        group, field_name = e.name.split('.', 1)
        source = (f'identified by shark-identify on {date} from {names} '
                  f'({"sensors" if from_sensors else "ground truth"}): 95 % interval [{e.low:.6g}, {e.high:.6g}] '
                  f'{e.unit}, start {e.start:.6g}')
        document.setdefault(group, {})[field_name] = {'value': float(f'{e.value:.8g}'), 'unit': e.unit,
                                                      'source': source}
    return document


def plot(problem: Problem, result: Fit, path: Path) -> None:
    """Measured against fitted (and the start) for every channel of every bag, one PNG."""
    import matplotlib  # noqa: PLC0415 - slow to import; only here

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    thetas = [problem.initial_theta, result.theta]
    sets = [problem.parameters(theta) for theta in thetas]
    drives = [problem.drive(theta, j) for theta in thetas for j in range(len(problem.recordings))]
    runs = problem.simulate(np.stack([pack(p) for p in sets for _ in problem.recordings]),
                            np.stack([servo.bank_limits(p) for p in sets for _ in problem.recordings]), drives,
                            problem.dt, problem.sample_period, problem.imu_point)
    rows = max(len(r.channels) for r in problem.recordings)
    cols = len(problem.recordings)
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 1.6 * rows), sharex='col', squeeze=False)
    for j, rec in enumerate(problem.recordings):
        for i, c in enumerate(rec.channels):
            ax = axes[i, j]
            start_values = predicted(c, runs, j, sets[0])
            fitted = predicted(c, runs, len(problem.recordings) + j, sets[1])
            offset = -bias_fit(c, fitted - c.values)
            ax.plot(c.t, c.values, ',', color='0.5', label='measured')
            ax.plot(c.t, start_values - bias_fit(c, start_values - c.values), lw=0.8,
                    color='tab:orange', label='start')
            ax.plot(c.t, fitted + offset, lw=0.8, color='tab:blue', label='fitted')
            ax.set_ylabel(c.name, fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0, j].set_title(rec.bag.name, fontsize=9)
        axes[len(rec.channels) - 1, j].set_xlabel('t from the run start, s')
    axes[0, 0].legend(fontsize=7, loc='upper right')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def report_lines(result: Fit) -> list[str]:
    """The table of estimates, then the correlation matrix, residuals and warnings."""
    lines = [f'{"coefficient":28s} {"start":>12s} {"estimate":>12s}   95 % interval', '']
    for e in result.estimates:
        flag = '' if e.identifiable else '   NOT IDENTIFIABLE'
        lines.append(f'{e.name:28s} {e.start:12.6g} {e.value:12.6g}   [{e.low:.6g}, {e.high:.6g}] {e.unit}{flag}')
    lines += ['', 'correlation of the estimates:']
    for e, row in zip(result.estimates, result.correlation, strict=True):
        lines.append(f'  {e.name:28s} ' + ' '.join(f'{v:+.3f}' for v in row))
    lines.append(f'singular values of the scaled Jacobian: {" ".join(f"{s:.3g}" for s in result.singular_values)}')
    lines.append(f'reduced chi-square {result.chi2_reduced:.3g} over {result.samples} samples, '
                 f'{result.iterations} evaluations, {"converged" if result.converged else "NOT converged"}: '
                 f'{result.message}')
    for bag, per in result.residual_rms.items():
        lines.append(f'residual RMS, {bag}: ' + ', '.join(
            f'{k} {v:.3g} (start {result.start_rms[bag][k]:.3g})' for k, v in per.items()))
    lines += [f'warning: {w}' for w in result.warnings()]
    return lines


def identify(bags: Sequence[Path], names: Sequence[str], params: SharkParameters, from_sensors: bool = False,
             dt: float = 1e-3, simulate: Simulator = simulate_driven, identifiable_within: float = 0.1,
             max_correlation: float = 0.95) -> tuple[Problem, Fit]:
    """Read the bags and fit the coefficients ``names``; the problem (for plots) and the fit."""
    coefficients = tuple(coefficient(n) for n in names)
    if len({c.name for c in coefficients}) != len(coefficients):
        raise IdentifyError('--fit: a coefficient is named twice')
    recordings = tuple(recording(b, params, from_sensors, dt) for b in bags)
    problem = Problem(params, coefficients, recordings, dt, simulate, fit_initial_attitude=from_sensors)
    return problem, fit(problem, identifiable_within, max_correlation)


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point."""
    parser = argparse.ArgumentParser(prog='shark-identify', description=__doc__.splitlines()[0])
    parser.add_argument('bags', type=Path, nargs='+', metavar='BAG', help='bag folders')
    parser.add_argument('--fit', nargs='+', required=True, metavar='NAME',
                        help='coefficients to fit, as config/shark.yaml names them (damping.N_r, tail.link_length)')
    parser.add_argument('--from-sensors', action='store_true',
                        help='fit the IMU, depth and altimeter topics instead of ground-truth odometry')
    parser.add_argument('--out', type=Path, required=True, metavar='OVERLAY.yaml',
                        help='overlay to write; the report (.json) and plot (.png) go beside it')
    parser.add_argument('--dt', type=float, default=1e-3, help="replay step, s: the simulator's (default 1 ms)")
    parser.add_argument('--identifiable-within', type=float, default=0.1,
                        help='widest 95 %% interval, relative to the value, of an identifiable coefficient')
    parser.add_argument('--max-correlation', type=float, default=0.95,
                        help='largest correlation with another estimate of an identifiable coefficient')
    parser.add_argument('--dask', action='store_true', help='run the replays on a local Dask cluster')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='run the replays on the Dask cluster of this scheduler (implies --dask)')
    parser.add_argument('--workers', type=int, default=2, help='workers of the local Dask cluster')
    add_robot_parameters_argument(parser)
    args = parser.parse_args(argv)
    try:
        params = load_parameter_files(args.params)
    except (ParameterError, OSError) as err:
        print(f'shark-identify: {err}', file=sys.stderr)
        return 2
    started = time.monotonic()
    try:
        if args.dask or args.scheduler:
            from shark_sim import distributed  # noqa: PLC0415 - dask is slow to import; only here

            with distributed.client(args.scheduler, args.workers) as client:
                simulate = distributed.driven_simulator(client)
                problem, result = identify(args.bags, args.fit, params, args.from_sensors, args.dt, simulate,
                                           args.identifiable_within, args.max_correlation)
                args.out.parent.mkdir(parents=True, exist_ok=True)
                plot(problem, result, args.out.with_suffix('.png'))
        else:
            problem, result = identify(args.bags, args.fit, params, args.from_sensors, args.dt,
                                       identifiable_within=args.identifiable_within,
                                       max_correlation=args.max_correlation)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            plot(problem, result, args.out.with_suffix('.png'))
    except (IdentifyError, BagError) as err:
        print(f'shark-identify: {err}', file=sys.stderr)
        return 2
    document = overlay_document(result, args.bags, args.from_sensors)
    header = (f'# Parameter overlay written by shark-identify: merge it over the base set with\n'
              f'#   --robot-parameters BASE {args.out.name} (tools), robot_parameters:=BASE:{args.out.name} (nodes)\n')
    args.out.write_text(header + yaml.safe_dump(document, sort_keys=False, width=120), encoding='utf-8')
    args.out.with_suffix('.json').write_text(json.dumps(document[PROVENANCE], indent=2), encoding='utf-8')
    for line in report_lines(result):
        print(line)
    print(f'wrote {args.out}, {args.out.with_suffix(".json")} and {args.out.with_suffix(".png")} '
          f'in {time.monotonic() - started:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
