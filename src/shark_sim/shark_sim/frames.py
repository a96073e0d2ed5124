"""The one conversion from the model's NED/FRD to REP-103's ENU/FLU.

Positions: ENU = (east, north, up) = (y, x, -z) of NED. Body vectors: FLU = (x, -y, -z)
of FRD. Orientation: R_enu_flu = P R_ned_frd Q with P the NED->ENU and Q the
FLU->FRD permutations (both their own inverse).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from shark_sim.jit import cached_njit
from shark_sim.model.dynamics import R_zyx

FloatArray = NDArray[np.float64]

# Compiled: the simulator converts every published state with these, hundreds of times per sim second.
_jit = cached_njit(nogil=True, error_model='numpy')


@_jit
def ned_to_enu(position: FloatArray) -> FloatArray:
    """(north, east, down) -> (east, north, up), m."""
    out = np.empty(3)
    out[0], out[1], out[2] = position[1], position[0], -position[2]
    return out


@_jit
def frd_to_flu(vector: FloatArray) -> FloatArray:
    """Body (forward, right, down) -> (forward, left, up)."""
    out = np.empty(3)
    out[0], out[1], out[2] = vector[0], -vector[1], -vector[2]
    return out


@_jit
def R_enu_flu(phi: float, theta: float, psi: float) -> FloatArray:
    """Rotation (3, 3) from body FLU to ENU for NED/FRD Euler angles (rad): P R_zyx Q, the permutations applied."""
    rot = R_zyx(phi, theta, psi)
    out = np.empty((3, 3))
    for j in range(3):
        sign = 1.0 if j == 0 else -1.0  # Q: FLU -> FRD flips y and z
        out[0, j] = sign * rot[1, j]  # P: ENU's x is NED's east, y its north, z minus its down
        out[1, j] = sign * rot[0, j]
        out[2, j] = -sign * rot[2, j]
    return out


@_jit
def quaternion_from_matrix(rot: FloatArray) -> FloatArray:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd's method)."""
    trace = rot[0, 0] + rot[1, 1] + rot[2, 2]
    q = np.empty(4)
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q[0] = (rot[2, 1] - rot[1, 2]) / s
        q[1] = (rot[0, 2] - rot[2, 0]) / s
        q[2] = (rot[1, 0] - rot[0, 1]) / s
        q[3] = s / 4
    else:
        i = 0
        if rot[1, 1] > rot[i, i]:
            i = 1
        if rot[2, 2] > rot[i, i]:
            i = 2
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + rot[i, i] - rot[j, j] - rot[k, k])
        q[i] = s / 4
        q[j] = (rot[j, i] + rot[i, j]) / s
        q[k] = (rot[k, i] + rot[i, k]) / s
        q[3] = (rot[k, j] - rot[j, k]) / s
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    sign = -1.0 if q[3] < 0 else 1.0
    for n in range(4):
        q[n] = sign * q[n] / norm
    return q


ODOMETRY_NUMBERS = 13  # odometry_numbers' length


@_jit
def odometry_numbers(x: FloatArray) -> FloatArray:
    """Ground truth of state ``x`` (12,) in ROS frames, (13,): the ENU position (m), the ENU<-FLU quaternion
    (x, y, z, w), then the FLU linear (m/s) and angular (rad/s) velocities: nav_msgs/Odometry's numbers in
    its order, in one compiled call (the simulator's ground truth at 50 Hz)."""
    out = np.empty(ODOMETRY_NUMBERS)
    out[0:3] = ned_to_enu(x[0:3])
    out[3:7] = quaternion_from_matrix(R_enu_flu(x[3], x[4], x[5]))
    out[7:10] = frd_to_flu(x[6:9])
    out[10:13] = frd_to_flu(x[9:12])
    return out


@_jit
def quaternion_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product a b of quaternions (x, y, z, w): rotation b, then a."""
    ax, ay, az, aw = a[0], a[1], a[2], a[3]
    bx, by, bz, bw = b[0], b[1], b[2], b[3]
    out = np.empty(4)
    out[0] = aw * bx + ax * bw + ay * bz - az * by
    out[1] = aw * by - ax * bz + ay * bw + az * bx
    out[2] = aw * bz + ax * by - ay * bx + az * bw
    out[3] = aw * bw - ax * bx - ay * by - az * bz
    return out


@_jit
def axis_angle_quaternion(axis: FloatArray, angle: float) -> FloatArray:
    """Quaternion (x, y, z, w) of a rotation by ``angle`` (rad) about the unit ``axis``."""
    half = 0.5 * angle
    s = math.sin(half)
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = axis[0] * s, axis[1] * s, axis[2] * s, math.cos(half)
    return out


def axis_angle_matrix(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation (3, 3) by ``angle`` (rad) about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    out: FloatArray = np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * (skew @ skew)
    return out


def rpy_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """URDF's fixed-axis roll-pitch-yaw rotation, Rz(yaw) Ry(pitch) Rx(roll)."""
    return axis_angle_matrix(np.array([0.0, 0.0, 1.0]), yaw) @ axis_angle_matrix(
        np.array([0.0, 1.0, 0.0]), pitch) @ axis_angle_matrix(np.array([1.0, 0.0, 0.0]), roll)
