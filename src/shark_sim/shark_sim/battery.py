"""The Li-Po pack and what drains it: the electronics, the servos' and the stepper's work.

The pack is a Thevenin cell without relaxation: terminal voltage = cells x
(open-circuit voltage at the state of charge - I R_cell). A load of power P draws
the current that supplies P at the terminals, I = (E - sqrt(E^2 - 4 R P)) / (2 R),
and the charge falls by the integral of I (coulomb counting, as a fuel gauge
does). Past what the pack can deliver (E^2 < 4 R P) it gives its maximum power,
E^2 / 4R.

The loads (:func:`supply_power`): a constant base load of the electronics;
each servo's quiescent draw plus its shaft power |tau omega| over its efficiency
(:class:`TailLoad`, the tail joints' torques from :func:`tail_joint_torques`); the stepper's coil
power while the weight moves, a standby draw while it holds. The fins' hinge
moments are unknown (the paper's fit gives lift and drag, not the moment about
the fin's shaft), so the fin servos draw their quiescent power only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shark_description.parameters import Battery, Electrical, SharkParameters
from shark_sim.jit import cached_njit
from shark_sim.model.dynamics import N_KIN

FloatArray = NDArray[np.float64]
N_SERVOS = 5


@dataclass(frozen=True)
class BatteryReading:
    """What a fuel gauge reports: terminal voltage (V), current (A, drawn positive), charge (C), fraction."""

    voltage: float
    current: float
    charge: float
    fraction: float
    cell_voltage: float


class LipoPack:
    """One pack, drained by loads of given power.

    Args:
        battery: The pack's figures.
        capacity: Overrides the rated capacity, C (a test's tiny pack); None for the rated one.
        initial_fraction: State of charge at the start, 0 to 1.

    """

    def __init__(self, battery: Battery, capacity: float | None = None, initial_fraction: float = 1.0) -> None:
        if not 0.0 <= initial_fraction <= 1.0:
            msg = f'initial_fraction: {initial_fraction} outside [0, 1]'
            raise ValueError(msg)
        self._battery = battery
        self.capacity = battery.capacity if capacity is None else float(capacity)
        if not self.capacity > 0.0:
            msg = f'capacity: {self.capacity} C must be positive'
            raise ValueError(msg)
        self.charge = initial_fraction * self.capacity
        self.current = 0.0
        self.energy_used = 0.0  # J delivered at the terminals

    @property
    def fraction(self) -> float:
        """State of charge, 0 (empty) to 1 (full)."""
        return min(max(self.charge / self.capacity, 0.0), 1.0)

    def open_circuit_voltage(self) -> float:
        """The pack's resting voltage at its state of charge, V."""
        curve = self._battery.cell_ocv
        position = self.fraction * (len(curve) - 1)  # the curve's points are evenly spaced in charge
        low = min(int(position), len(curve) - 2)
        return self._battery.cells * (curve[low] + (curve[low + 1] - curve[low]) * (position - low))

    def draw(self, power: float, dt: float) -> None:
        """Supply ``power`` (W, >= 0) at the terminals for ``dt`` s."""
        emf = self.open_circuit_voltage()
        resistance = self._battery.cells * self._battery.cell_resistance
        if resistance <= 0.0:
            current = power / emf
        else:
            deliverable = emf * emf / (4.0 * resistance)
            supplied = min(power, deliverable)
            current = (emf - math.sqrt(max(emf * emf - 4.0 * resistance * supplied, 0.0))) / (2.0 * resistance)
        self.current = current
        self.energy_used += (emf - resistance * current) * current * dt
        self.charge = max(self.charge - current * dt, 0.0)

    def terminal_voltage(self) -> float:
        """Voltage at the terminals under the present current, V."""
        return self.open_circuit_voltage() - self._battery.cells * self._battery.cell_resistance * self.current

    def reading(self) -> BatteryReading:
        """The gauge's view now."""
        voltage = self.terminal_voltage()
        return BatteryReading(voltage, self.current, self.charge, self.fraction, voltage / self._battery.cells)


def tail_joint_torques(params: SharkParameters, link_length: float, kin: FloatArray) -> FloatArray:
    """Torques (3,) the tail servos apply at joints 1-3, N m, about body +z, for kinematics ``kin`` (9,).

    Each link's midpoint moves with the chain (the hull's own motion left out); its
    servo must accelerate the links beyond it (their mass) and push the water
    aside (their lateral added mass, the reactive force of model.md section 4):
    tau_i = sum over j >= i of (r_j - p_i) x (m_j a_j + A_j (a_j . n_j) n_j),
    r_j the midpoints, p_i the joints.
    """
    tail = params.tail
    return _torques(np.array(tail.link_mass, dtype=np.float64), np.array(tail.link_added_mass, dtype=np.float64),
                    float(tail.joint1_x), float(link_length), np.asarray(kin, dtype=np.float64))


@cached_njit(nogil=True)
def _torques(link_mass: FloatArray, added_mass: FloatArray, joint1_x: float, length: float,
             kin: FloatArray) -> FloatArray:
    """tail_joint_torques, compiled: the simulator calls it every servo frame."""
    theta = theta_dot = theta_ddot = 0.0
    ax = ay = 0.0
    px, py = joint1_x, 0.0
    joints = np.empty((3, 2))
    mids = np.empty((3, 2))
    loads = np.empty((3, 2))
    for i in range(3):
        theta += kin[i]
        theta_dot += kin[3 + i]
        theta_ddot += kin[6 + i]
        ct, st = math.cos(theta), math.sin(theta)
        dx, dy, nx, ny = -ct, -st, st, -ct
        ox = theta_ddot * nx - theta_dot * theta_dot * dx
        oy = theta_ddot * ny - theta_dot * theta_dot * dy
        mid_ax, mid_ay = ax + 0.5 * length * ox, ay + 0.5 * length * oy
        normal = added_mass[i] * (mid_ax * nx + mid_ay * ny)
        loads[i, 0] = link_mass[i] * mid_ax + normal * nx
        loads[i, 1] = link_mass[i] * mid_ay + normal * ny
        joints[i, 0], joints[i, 1] = px, py
        mids[i, 0], mids[i, 1] = px + 0.5 * length * dx, py + 0.5 * length * dy
        ax, ay = ax + length * ox, ay + length * oy
        px, py = px + length * dx, py + length * dy
    torques = np.zeros(3)
    for i in range(3):
        for j in range(i, 3):
            rx, ry = mids[j, 0] - joints[i, 0], mids[j, 1] - joints[i, 1]
            torques[i] += rx * loads[j, 1] - ry * loads[j, 0]
    return torques


def supply_power(electrical: Electrical, shaft: float, stepper_moving: bool) -> float:
    """Power drawn from the battery, W, with the tail servos delivering ``shaft`` W at their shafts."""
    stepper = electrical.stepper_moving if stepper_moving else electrical.stepper_holding
    return electrical.base_load + N_SERVOS * electrical.servo_idle + shaft / electrical.servo_efficiency + stepper


class TailLoad:
    """The tail servos' shaft power over each firmware frame, from the joints' angles at the frame's ends.

    The joints' mean rate and acceleration over a frame come from their angles, as
    the firmware would see them: the servo model's own rate and acceleration jump at
    the very step a new setpoint takes over, which is where the frame samples.

    Args:
        params: The robot's parameter set (the links' masses and added masses).
        link_length: Each tail link's length, m.
        frame: The firmware's frame, s.

    """

    def __init__(self, params: SharkParameters, link_length: float, frame: float) -> None:
        tail = params.tail
        self._link_mass = np.array(tail.link_mass, dtype=np.float64)
        self._added_mass = np.array(tail.link_added_mass, dtype=np.float64)
        self._joint1_x = float(tail.joint1_x)
        self._length = float(link_length)
        self.frame = frame
        # Angles (rad), mean rates (rad/s) and accelerations (rad/s^2) of the frame that ended last.
        self.kinematics = np.zeros(N_KIN)

    def shaft_power(self, angles: FloatArray) -> float:
        """Shaft power (W) of the frame that ends with the joints at ``angles`` (3,), rad: sum |tau omega|."""
        return float(_frame_shaft_power(self._link_mass, self._added_mass, self._joint1_x, self._length,
                                        np.ascontiguousarray(angles, dtype=np.float64), self.frame, self.kinematics))


@cached_njit(nogil=True)
def _frame_shaft_power(link_mass: FloatArray, added_mass: FloatArray, joint1_x: float, length: float,
                       angles: FloatArray, frame: float, kin: FloatArray) -> float:
    """TailLoad.shaft_power, compiled: ``kin`` (9,) holds the last frame's kinematics and takes this one's.

    The same operations as tail_joint_torques, then numpy's sum of |tau omega| on the kinematics numpy
    would build (the sum of three in numpy's order, left to right).
    """
    for j in range(3):
        rate = (angles[j] - kin[j]) / frame
        kin[6 + j] = (rate - kin[3 + j]) / frame
        kin[3 + j] = rate
        kin[j] = angles[j]
    torques = _torques(link_mass, added_mass, joint1_x, length, kin)
    shaft = 0.0
    for j in range(3):
        shaft += abs(torques[j] * kin[3 + j])
    return shaft
