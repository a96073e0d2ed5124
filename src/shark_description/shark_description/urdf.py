"""URDF of the robotic shark, generated from the parameter set.

Frames follow REP-103 (x forward, y left, z up); ``base_link`` is the CG with the
weight centred. Joint signs match the model: the tail joints turn about body
down (axis 0 0 -1), so a positive angle swings the tail to port; the pectoral fins
turn about +y, so a positive angle puts the leading edge down (lift downward); the
weight slides along +x. Every child link gets the inertia of a solid box of its
size; the ``hull`` link takes the remainder, so the whole robot has exactly the
parameter set's mass, CG and inertia with the joints at zero. ``base_link`` itself
is massless and holds the hull by a fixed joint at its own origin: KDL (and so
robot_state_publisher) ignores a root link's inertia and warns about it.
"""

from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shark_description.errors import DescriptionError
from shark_description.joints import FIN_JOINTS, FIN_SIDES, TAIL_JOINTS, WEIGHT_JOINT
from shark_description.parameters import SharkParameters, add_robot_parameters_argument, load_parameter_files
from shark_description.share import share_directory

FloatArray = NDArray[np.float64]

# Geometry used only for visuals and the child links' inertia (m).
_TAIL_LINK_WIDTH = (0.12, 0.10, 0.08)
_TAIL_LINK_HEIGHT = (0.24, 0.20, 0.16)
_FIN_THICKNESS = 0.01
_CAUDAL_THICKNESS = 0.01
_WEIGHT_SIZE = (0.04, 0.04, 0.04)


@dataclass(frozen=True)
class _Body:
    """A link's mass, CG in base_link (FLU, m) and inertia about its CG (kg m^2)."""

    name: str
    mass: float
    center: FloatArray
    inertia: FloatArray


def _box_inertia(mass: float, size: tuple[float, float, float]) -> FloatArray:
    x, y, z = size
    return np.diag([mass * (y * y + z * z), mass * (x * x + z * z), mass * (x * x + y * y)]) / 12.0


def _shift(mass: float, offset: FloatArray) -> FloatArray:
    """Parallel-axis term m (|r|^2 E - r r^T)."""
    return mass * (float(offset @ offset) * np.eye(3) - np.outer(offset, offset))


def hull_length(params: SharkParameters) -> float:
    """Length of the rigid hull from the nose to joint 1 (m)."""
    tail = params.tail
    return params.rigid_body.length - 3 * tail.link_length - tail.caudal_fin_length


def _child_bodies(params: SharkParameters) -> list[_Body]:
    tail, fin = params.tail, params.pectoral_fins
    bodies = []
    x = tail.joint1_x
    for i in range(3):
        size = (tail.link_length, _TAIL_LINK_WIDTH[i], _TAIL_LINK_HEIGHT[i])
        center = np.array([x - tail.link_length / 2.0, 0.0, 0.0])
        bodies.append(_Body(f'tail_link_{i + 1}', tail.link_mass[i], center,
                            _box_inertia(tail.link_mass[i], size)))
        x -= tail.link_length
    chord = fin.area / fin.span
    for side, y in (('port', fin.y), ('starboard', -fin.y)):
        center = np.array([fin.x, y, -fin.z])
        bodies.append(_Body(f'pectoral_fin_{side}', fin.mass, center,
                            _box_inertia(fin.mass, (chord, fin.span, _FIN_THICKNESS))))
    weight = params.barycenter.weight_mass
    bodies.append(_Body('barycenter_weight', weight, np.zeros(3), _box_inertia(weight, _WEIGHT_SIZE)))
    return bodies


def _hull_body(params: SharkParameters, children: list[_Body]) -> _Body:
    """The hull's share: total minus the children, about its own CG."""
    rb = params.rigid_body
    mass = rb.mass - sum(b.mass for b in children)
    if mass <= 0.0:
        raise DescriptionError(f'the links weigh {rb.mass - mass:g} kg, more than the robot ({rb.mass:g} kg)')
    center = -sum((b.mass * b.center for b in children), np.zeros(3)) / mass
    total = np.diag([rb.inertia_x, rb.inertia_y, rb.inertia_z])
    inertia = total - _shift(mass, center)
    for body in children:
        inertia = inertia - body.inertia - _shift(body.mass, body.center)
    eigen = np.linalg.eigvalsh(inertia)
    if eigen.min() <= 0.0 or 2 * eigen.max() > eigen.sum() + 1e-12:
        raise DescriptionError(f'hull inertia {np.round(eigen, 5)} is not physical: the links carry too much')
    return _Body('hull', mass, center, inertia)


def _fmt(value: float) -> str:
    return f'{value + 0.0:.9g}'  # + 0.0 turns -0.0 into 0.0


def _xyz(vector: Sequence[float] | FloatArray) -> str:
    return ' '.join(_fmt(v) for v in vector)


def _inertial(link: ET.Element, body: _Body, origin: FloatArray) -> None:
    inertial = ET.SubElement(link, 'inertial')
    ET.SubElement(inertial, 'origin', xyz=_xyz(body.center - origin), rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value=_fmt(body.mass))
    i = body.inertia
    ET.SubElement(inertial, 'inertia', ixx=_fmt(i[0, 0]), ixy=_fmt(i[0, 1]), ixz=_fmt(i[0, 2]),
                  iyy=_fmt(i[1, 1]), iyz=_fmt(i[1, 2]), izz=_fmt(i[2, 2]))


def _visual(link: ET.Element, origin: Sequence[float], geometry: str, rpy: str = '0 0 0',
            **attributes: str) -> None:
    visual = ET.SubElement(link, 'visual')
    ET.SubElement(visual, 'origin', xyz=_xyz(origin), rpy=rpy)
    shape = ET.SubElement(visual, 'geometry')
    ET.SubElement(shape, geometry, attrib=attributes)


def _joint(robot: ET.Element, name: str, kind: str, parent: str, child: str, origin: Sequence[float],
           axis: str | None = None, limit: tuple[float, float, float, float] | None = None,
           rpy: str = '0 0 0') -> None:
    joint = ET.SubElement(robot, 'joint', name=name, type=kind)
    ET.SubElement(joint, 'parent', link=parent)
    ET.SubElement(joint, 'child', link=child)
    ET.SubElement(joint, 'origin', xyz=_xyz(origin), rpy=rpy)
    if axis is not None:
        ET.SubElement(joint, 'axis', xyz=axis)
    if limit is not None:
        lower, upper, effort, velocity = limit
        ET.SubElement(joint, 'limit', lower=_fmt(lower), upper=_fmt(upper), effort=_fmt(effort),
                      velocity=_fmt(velocity))


def build_urdf(params: SharkParameters) -> str:
    """The robot's URDF as a string."""
    tail, fin, bary = params.tail, params.pectoral_fins, params.barycenter
    children = _child_bodies(params)
    hull = _hull_body(params, children)
    by_name = {b.name: b for b in children}
    robot = ET.Element('robot', name='shark')
    robot.append(ET.Comment(' generated by shark-urdf from config/shark.yaml; do not edit by hand '))

    ET.SubElement(robot, 'link', name='base_link')
    link = ET.SubElement(robot, 'link', name='hull')
    length = hull_length(params)
    _visual(link, (tail.joint1_x + length / 2.0, 0.0, 0.0), 'cylinder', rpy=f'0 {_fmt(math.pi / 2)} 0',
            radius=_fmt(params.rigid_body.hull_width / 2.0), length=_fmt(length))
    _inertial(link, hull, np.zeros(3))
    _joint(robot, 'hull_joint', 'fixed', 'base_link', 'hull', (0.0, 0.0, 0.0))

    parent, x = 'base_link', tail.joint1_x
    servo = params.joint_servo
    for i in range(3):
        name = f'tail_link_{i + 1}'
        link = ET.SubElement(robot, 'link', name=name)
        _visual(link, (-tail.link_length / 2.0, 0.0, 0.0), 'box',
                size=_xyz((tail.link_length, _TAIL_LINK_WIDTH[i], _TAIL_LINK_HEIGHT[i])))
        _inertial(link, by_name[name], np.array([x, 0.0, 0.0]))
        origin = (x, 0.0, 0.0) if i == 0 else (-tail.link_length, 0.0, 0.0)
        _joint(robot, TAIL_JOINTS[i], 'revolute', parent, name, origin, axis='0 0 -1',
               limit=(-servo.angle_limit, servo.angle_limit, 5.0, servo.rate_limit))
        parent, x = name, x - tail.link_length

    link = ET.SubElement(robot, 'link', name='caudal_fin')
    _visual(link, (-tail.caudal_fin_length / 2.0, 0.0, 0.0), 'box',
            size=_xyz((tail.caudal_fin_length, _CAUDAL_THICKNESS, tail.caudal_fin_height)))
    _joint(robot, 'caudal_fin_joint', 'fixed', parent, 'caudal_fin', (-tail.link_length, 0.0, 0.0))

    chord = fin.area / fin.span
    for side, joint in zip(FIN_SIDES, FIN_JOINTS, strict=True):
        name = f'pectoral_fin_{side}'
        link = ET.SubElement(robot, 'link', name=name)
        _visual(link, (0.0, 0.0, 0.0), 'box', size=_xyz((chord, fin.span, _FIN_THICKNESS)))
        body = by_name[name]
        _inertial(link, body, body.center)
        limit = params.fin_servo.angle_limit
        _joint(robot, joint, 'revolute', 'base_link', name, tuple(body.center), axis='0 1 0',
               limit=(-limit, limit, 2.0, params.fin_servo.rate_limit))

    link = ET.SubElement(robot, 'link', name='barycenter_weight')
    _visual(link, (0.0, 0.0, 0.0), 'box', size=_xyz(_WEIGHT_SIZE))
    _inertial(link, by_name['barycenter_weight'], np.zeros(3))
    rate = bary.max_step_rate / (2.0 * math.pi / bary.step_angle * bary.microsteps) * bary.screw_lead
    _joint(robot, WEIGHT_JOINT, 'prismatic', 'base_link', 'barycenter_weight', (0.0, 0.0, 0.0),
           axis='1 0 0', limit=(-bary.travel, bary.travel, 20.0, rate))

    for name, sensor, rpy in (('imu_link', params.imu, '0 0 0'),
                              ('depth_link', params.depth_sensor, '0 0 0'),
                              # REP-145/sensor_msgs/Range: the beam runs along the frame's +x, here down.
                              ('altimeter_link', params.altimeter, f'0 {_fmt(math.pi / 2)} 0')):
        ET.SubElement(robot, 'link', name=name)
        _joint(robot, f'{name}_joint', 'fixed', 'base_link', name, (sensor.x, 0.0, -sensor.z), rpy=rpy)

    ET.indent(robot, space='  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'


def default_urdf_file() -> Path:
    """Path of the committed URDF in the package's share directory."""
    return share_directory('shark_description', 'urdf/shark.urdf') / 'urdf' / 'shark.urdf'


def main(argv: Sequence[str] | None = None) -> int:
    """shark-urdf: print the URDF, or write it with --out."""
    parser = argparse.ArgumentParser(prog='shark-urdf', description='Generate the shark URDF from its parameters.')
    add_robot_parameters_argument(parser)
    parser.add_argument('--out', type=Path, default=None, help='write here instead of stdout')
    args = parser.parse_args(argv)
    try:
        text = build_urdf(load_parameter_files(args.params))
    except DescriptionError as err:
        print(f'shark-urdf: {err}', file=sys.stderr)
        return 2
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main())
