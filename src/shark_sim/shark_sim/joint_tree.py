"""The URDF's joint tree: joint_states and /tf from the joint positions, /tf_static of the fixed joints.

:func:`read_joints` reads each joint's origin, axis and type from the URDF;
:class:`JointTree` turns the servo bank's angles and the weight's position into
sensor_msgs/JointState and the tf2 transforms along those joints (REP-105: odom ->
base_link -> the links), as CDR bytes (:mod:`shark_types.wire`). Angles in rad,
positions in m, stamps in ns.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shark_sim.fill import stamp_into, write_into
from shark_sim.frames import (
    axis_angle_quaternion,
    odometry_numbers,
    quaternion_from_matrix,
    quaternion_multiply,
    rpy_matrix,
)
from shark_sim.jit import cached_njit
from shark_sim.outputs import Odometry, compiled_writes
from shark_sim.servo import S_ANGLE, S_RATE
from shark_types import typestore
from shark_types.wire import Template

FloatArray = NDArray[np.float64]
_XYZ, _XYZW = ('x', 'y', 'z'), ('x', 'y', 'z', 'w')


def _paths(prefix: str, names: tuple[str, ...]) -> list[str]:
    return [f'{prefix}.{n}' for n in names]


@dataclass(frozen=True)
class UrdfJoint:
    """A joint's place in the tree: origin in the parent, axis, type."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: FloatArray
    rotation: FloatArray
    axis: FloatArray

    @property
    def quaternion(self) -> FloatArray:
        """The origin's rotation as a quaternion (x, y, z, w)."""
        return quaternion_from_matrix(self.rotation)


def read_joints(path: Path) -> list[UrdfJoint]:
    """The joints of a URDF file."""
    joints = []

    def numbers(element: ET.Element | None, key: str, default: str) -> list[float]:
        return [float(v) for v in (element.get(key, default) if element is not None else default).split()]

    for joint in ET.parse(path).getroot().findall('joint'):
        parent, child = joint.find('parent'), joint.find('child')
        joints.append(UrdfJoint(
            joint.get('name', ''), joint.get('type', ''),
            parent.get('link', '') if parent is not None else '', child.get('link', '') if child is not None else '',
            np.array(numbers(joint.find('origin'), 'xyz', '0 0 0')),
            rpy_matrix(*numbers(joint.find('origin'), 'rpy', '0 0 0')),
            np.array(numbers(joint.find('axis'), 'xyz', '1 0 0'))))
    return joints


@cached_njit(nogil=True, error_model='numpy')
def _moving_transforms(values: FloatArray, base: FloatArray, angles: FloatArray, revolute_slots: NDArray[np.intp],
                       revolute_index: NDArray[np.intp], origins: FloatArray, axes: FloatArray,
                       prismatic_slots: NDArray[np.intp], prismatic_index: NDArray[np.intp], origin_xyz: FloatArray,
                       directions: FloatArray) -> None:
    """/tf's changing numbers into ``values``: odom -> base_link from ``base`` (7,), then each moving joint.

    A revolute joint's rotation is its origin's, then its angle about its axis; a prismatic
    joint's translation is its origin's plus its position along its axis in the parent
    (``directions``). ``angles`` holds the joints' positions by index (rad or m).
    """
    for i in range(7):
        values[i] = base[i]
    for k in range(prismatic_slots.shape[0]):
        q = angles[prismatic_index[k]]
        for i in range(3):
            values[prismatic_slots[k] + i] = origin_xyz[k, i] + directions[k, i] * q
    for k in range(revolute_slots.shape[0]):
        values[revolute_slots[k]:revolute_slots[k] + 4] = quaternion_multiply(
            origins[k], axis_angle_quaternion(axes[k], angles[revolute_index[k]]))


@cached_njit(nogil=True, error_model='numpy')
def _ground_truth(x: FloatArray, bank: FloatArray, x_w: float, ns: int, odom_values: FloatArray,
                  odom_index: NDArray[np.intp], odom_words: NDArray[np.int32], odom_slots: NDArray[np.intp],
                  state_values: FloatArray, state_index: NDArray[np.intp], state_words: NDArray[np.int32],
                  state_slots: NDArray[np.intp], tf_values: FloatArray, tf_index: NDArray[np.intp],
                  tf_words: NDArray[np.int32], tf_slots: NDArray[np.intp], numbers: FloatArray, angles: FloatArray,
                  revolute_slots: NDArray[np.intp], revolute_index: NDArray[np.intp], origins: FloatArray,
                  axes: FloatArray, prismatic_slots: NDArray[np.intp], prismatic_index: NDArray[np.intp],
                  origin_xyz: FloatArray, directions: FloatArray) -> None:
    """Odometry of state ``x``, joint_states of the servo ``bank`` (angles, rates) and the weight at ``x_w`` (m,
    its rate reported 0), and /tf along them, written into their messages stamped ``ns``
    (:meth:`JointTree.ground_truth`)."""
    odometry = odometry_numbers(x)
    write_into(odom_values, odom_index, odometry, 0)
    joints = bank.shape[0]
    for k in range(joints):
        angles[k] = bank[k, S_ANGLE]
        state_values[state_index[k]] = bank[k, S_ANGLE]
        state_values[state_index[joints + 1 + k]] = bank[k, S_RATE]
    angles[joints] = x_w
    state_values[state_index[joints]] = x_w
    state_values[state_index[2 * joints + 1]] = 0.0
    _moving_transforms(numbers, odometry, angles, revolute_slots, revolute_index, origins, axes, prismatic_slots,
                       prismatic_index, origin_xyz, directions)
    write_into(tf_values, tf_index, numbers, 0)
    stamp_into(odom_words, odom_slots, ns)
    stamp_into(state_words, state_slots, ns)
    stamp_into(tf_words, tf_slots, ns)


def _transforms(count: int) -> list[str]:
    return [f'transforms[{i}]' for i in range(count)]


class JointTree:
    """joint_states and /tf from joint positions; /tf_static of the fixed joints.

    Args:
        urdf: The robot's URDF file.
        names: The joints joint_states reports, in order (the servo bank's, then the weight's).

    """

    def __init__(self, urdf: Path, names: tuple[str, ...]) -> None:
        joints = read_joints(urdf)
        self._moving = [j for j in joints if j.kind != 'fixed']
        self._fixed = [j for j in joints if j.kind == 'fixed']
        self._index = {name: i for i, name in enumerate(names)}
        self._origins = {j.name: j.quaternion for j in joints}
        self._states = Template('sensor_msgs/msg/JointState', {
            'name': list(names), 'position': np.zeros(len(names)), 'velocity': np.zeros(len(names))})
        self._state_values = self._states.writer(['position', 'velocity'])
        frames = [('odom', 'base_link'), *((j.parent, j.child) for j in self._moving)]
        self._tf = self._tf_template(frames)
        self._tf_values = self._tf.writer([p for t in _transforms(len(frames)) for p in (
            *_paths(f'{t}.transform.translation', _XYZ), *_paths(f'{t}.transform.rotation', _XYZW))])
        # /tf's numbers in the writer's order: odom -> base_link's translation and rotation, then each moving
        # joint's. What never moves (a revolute joint's translation, a prismatic one's rotation) is set here once;
        # the rest is one compiled call per message (50 Hz on every sim second).
        self._tf_numbers = np.zeros(7 * len(frames))
        for k, joint in enumerate(self._moving):
            start = 7 * (k + 1)
            self._tf_numbers[start:start + 3] = joint.xyz
            self._tf_numbers[start + 3:start + 7] = self._origins[joint.name]
        revolute = [(k, j) for k, j in enumerate(self._moving) if j.kind != 'prismatic']
        prismatic = [(k, j) for k, j in enumerate(self._moving) if j.kind == 'prismatic']
        # Where each moving joint's position is in the positions given (the last, always 0.0, for a name not
        # reported), and its slot in /tf's numbers: its rotation's for a revolute one, its translation's else.
        self._revolute_slots = np.array([7 * (k + 1) + 3 for k, _ in revolute], dtype=np.intp)
        self._revolute_index = np.array([self._index.get(j.name, len(names)) for _, j in revolute], dtype=np.intp)
        self._revolute_origins = np.array([self._origins[j.name] for _, j in revolute]).reshape(-1, 4)
        self._revolute_axes = np.array([j.axis for _, j in revolute], dtype=np.float64).reshape(-1, 3)
        self._prismatic_slots = np.array([7 * (k + 1) for k, _ in prismatic], dtype=np.intp)
        self._prismatic_index = np.array([self._index.get(j.name, len(names)) for _, j in prismatic], dtype=np.intp)
        self._prismatic_xyz = np.array([j.xyz for _, j in prismatic], dtype=np.float64).reshape(-1, 3)
        self._prismatic_directions = np.array([j.rotation @ j.axis for _, j in prismatic],
                                              dtype=np.float64).reshape(-1, 3)
        self._angles = np.zeros(len(names) + 1)
        self._ground_truth_writes = (
            *compiled_writes(self._states, self._state_values), *compiled_writes(self._tf, self._tf_values),
            self._tf_numbers, self._angles, self._revolute_slots, self._revolute_index, self._revolute_origins,
            self._revolute_axes, self._prismatic_slots, self._prismatic_index, self._prismatic_xyz,
            self._prismatic_directions)

    @staticmethod
    def _tf_template(frames: list[tuple[str, str]]) -> Template:
        store_fields: dict[str, object] = {'transforms': [_transform_stamped(p, c) for p, c in frames]}
        return Template('tf2_msgs/msg/TFMessage', store_fields)

    def ground_truth(self, ns: int, x: FloatArray, bank: FloatArray, x_w: float,
                     odometry: Odometry) -> tuple[bytes, bytes, bytes]:
        """joint_states, Odometry and /tf at ``ns`` of the state ``x`` (12,), the servo ``bank``'s angles and
        rates and the weight at ``x_w`` (m), in one compiled call. joint_states has the positions and rates in
        the names' order, which must be the bank's joints in its order, then the weight's (its rate reported 0);
        Odometry is :meth:`shark_sim.outputs.Odometry.message` of the state; /tf is odom -> base_link (odometry's
        pose), then each moving joint at its position (a name not reported: 0)."""
        if len(self._index) != bank.shape[0] + 1:
            msg = f'ground_truth: {len(self._index)} joint names for {bank.shape[0]} servos and the weight'
            raise ValueError(msg)
        _ground_truth(x, bank, x_w, ns, *odometry.compiled_writes, *self._ground_truth_writes)
        return self._states.payload(), odometry.payload(), self._tf.payload()

    def tf_static(self, ns: int) -> bytes:
        """/tf_static: every fixed joint's origin."""
        template = self._tf_template([(j.parent, j.child) for j in self._fixed])
        template.writer([p for t in _transforms(len(self._fixed)) for p in (
            *_paths(f'{t}.transform.translation', _XYZ), *_paths(f'{t}.transform.rotation', _XYZW))])(
            np.concatenate([v for j in self._fixed for v in (j.xyz, self._origins[j.name])]))
        template.stamp(ns)
        return template.payload()


def _transform_stamped(parent: str, child: str) -> object:
    store = typestore()
    header = store.types['std_msgs/msg/Header'](
        stamp=store.types['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=parent)
    vector = store.types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    rotation = store.types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)
    transform = store.types['geometry_msgs/msg/Transform'](translation=vector, rotation=rotation)
    return store.types['geometry_msgs/msg/TransformStamped'](header=header, child_frame_id=child,
                                                             transform=transform)
