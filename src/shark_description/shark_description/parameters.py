"""The robot's parameter set as frozen dataclasses, and its YAML loader.

Every field is SI (radians for angles). The YAML file gives each entry as
``{value: ..., unit: ..., source: ...}``; the loader checks the unit against the
field's dimension, converts to SI, checks the range, and names the offending key
in every error. The ranges are sanity bounds for this class of robot, not design
limits: they catch a typo (a mass in grams, an angle in degrees passed as
radians), not a design choice.

Frames and signs follow Fossen: body FRD with the origin at the centre of gravity
(with the movable weight centred), earth NED, hydrodynamic derivatives with their
Fossen signs (added mass and damping derivatives are negative).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, TypeVar, cast, get_type_hints

import numpy as np
import yaml
from numpy.typing import NDArray

from shark_description.errors import ParameterError
from shark_description.share import share_directory
from shark_description.units import Dimension, to_si, units_of

FloatLike = TypeVar('FloatLike', float, NDArray[np.float64])  # a value, or an array of them elementwise

PACKAGE = 'shark_description'
DEFAULT_FILE = 'shark.yaml'

_INF = math.inf


def _spec(dimension: Dimension, low: float, high: float, size: int = 0) -> Any:
    """Declare a field: its dimension, inclusive range and (for tuples) length."""
    return field(metadata={'dimension': dimension, 'low': low, 'high': high, 'size': size})


D = Dimension


@dataclass(frozen=True)
class RigidBody:
    """Mass properties about the CG and overall size (model.md section 1)."""

    mass: float = _spec(D.MASS, 0.5, 100.0)
    inertia_x: float = _spec(D.INERTIA, 1e-4, 10.0)
    inertia_y: float = _spec(D.INERTIA, 1e-4, 10.0)
    inertia_z: float = _spec(D.INERTIA, 1e-4, 10.0)
    length: float = _spec(D.LENGTH, 0.1, 5.0)
    width: float = _spec(D.LENGTH, 0.05, 5.0)
    height: float = _spec(D.LENGTH, 0.05, 5.0)
    hull_width: float = _spec(D.LENGTH, 0.05, 5.0)


@dataclass(frozen=True)
class AddedMass:
    """Diagonal added-mass derivatives, Fossen signs (all negative)."""

    X_udot: float = _spec(D.MASS, -100.0, 0.0)
    Y_vdot: float = _spec(D.MASS, -100.0, 0.0)
    Z_wdot: float = _spec(D.MASS, -100.0, 0.0)
    K_pdot: float = _spec(D.INERTIA, -10.0, 0.0)
    M_qdot: float = _spec(D.INERTIA, -10.0, 0.0)
    N_rdot: float = _spec(D.INERTIA, -10.0, 0.0)


@dataclass(frozen=True)
class Damping:
    """Linear and quadratic damping derivatives, Fossen signs (all <= 0)."""

    X_u: float = _spec(D.LINEAR_DAMPING, -500.0, 0.0)
    Y_v: float = _spec(D.LINEAR_DAMPING, -500.0, 0.0)
    Z_w: float = _spec(D.LINEAR_DAMPING, -500.0, 0.0)
    K_p: float = _spec(D.ROTATIONAL_LINEAR_DAMPING, -100.0, 0.0)
    M_q: float = _spec(D.ROTATIONAL_LINEAR_DAMPING, -100.0, 0.0)
    N_r: float = _spec(D.ROTATIONAL_LINEAR_DAMPING, -100.0, 0.0)
    X_uu: float = _spec(D.QUADRATIC_DAMPING, -500.0, 0.0)
    Y_vv: float = _spec(D.QUADRATIC_DAMPING, -500.0, 0.0)
    Z_ww: float = _spec(D.QUADRATIC_DAMPING, -500.0, 0.0)
    K_pp: float = _spec(D.ROTATIONAL_QUADRATIC_DAMPING, -100.0, 0.0)
    M_qq: float = _spec(D.ROTATIONAL_QUADRATIC_DAMPING, -100.0, 0.0)
    N_rr: float = _spec(D.ROTATIONAL_QUADRATIC_DAMPING, -100.0, 0.0)


@dataclass(frozen=True)
class Restoring:
    """Gravity and buoyancy: W = B, the centre of buoyancy BG above the CG."""

    BG: float = _spec(D.LENGTH, 0.0, 0.2)


@dataclass(frozen=True)
class Environment:
    """Water and gravity."""

    rho: float = _spec(D.DENSITY, 900.0, 1100.0)
    g: float = _spec(D.ACCELERATION, 9.7, 9.9)
    surface_pressure: float = _spec(D.PRESSURE, 5e4, 1.5e5)

    def depth_from_pressure(self, pressure: FloatLike) -> FloatLike:
        """Depth (m, positive down) of a hydrostatic pressure (Pa, absolute), as the robot's firmware derives it."""
        return (pressure - self.surface_pressure) / (self.rho * self.g)


@dataclass(frozen=True)
class Tail:
    """The three-link tail (Lighthill reactive force, model.md section 4)."""

    joint1_x: float = _spec(D.LENGTH, -2.0, 0.0)
    link_length: float = _spec(D.LENGTH, 0.02, 1.0)
    link_added_mass: tuple[float, float, float] = _spec(D.MASS, 0.0, 20.0, size=3)
    link_mass: tuple[float, float, float] = _spec(D.MASS, 0.0, 5.0, size=3)
    caudal_fin_length: float = _spec(D.LENGTH, 0.0, 1.0)
    caudal_fin_height: float = _spec(D.LENGTH, 0.0, 1.0)


@dataclass(frozen=True)
class PectoralFins:
    """The two pectoral fins and the CFD fit of their coefficients (section 5)."""

    area: float = _spec(D.AREA, 1e-4, 1.0)
    span: float = _spec(D.LENGTH, 0.01, 2.0)
    x: float = _spec(D.LENGTH, -1.0, 1.0)
    y: float = _spec(D.LENGTH, 0.0, 1.0)
    z: float = _spec(D.LENGTH, -0.5, 0.5)
    lift_slope: float = _spec(D.PER_RAD, 0.0, 10.0)
    lift_at_zero: float = _spec(D.DIMENSIONLESS, -2.0, 2.0)
    drag_quadratic: float = _spec(D.PER_RAD2, -10.0, 10.0)
    drag_linear: float = _spec(D.PER_RAD, -10.0, 10.0)
    drag_at_zero: float = _spec(D.DIMENSIONLESS, 0.0, 2.0)
    fit_angle_limit: float = _spec(D.ANGLE, 0.0, math.pi / 2)
    mass: float = _spec(D.MASS, 0.0, 2.0)


@dataclass(frozen=True)
class Stabilizer:
    """Horizontal lifting surface of the tail and caudal fin (section 3).

    Slender-wing theory (R. T. Jones, NACA Report 835, 1946) gives its lift as
    L = (pi/4) rho V^2 b^2 alpha for trailing-edge span b, independent of area.
    """

    span: float = _spec(D.LENGTH, 0.0, 2.0)
    x: float = _spec(D.LENGTH, -2.0, 0.0)
    fit_angle_limit: float = _spec(D.ANGLE, 0.0, math.pi / 2)

    @property
    def lift_area(self) -> float:
        """S C_L,alpha = pi b^2 / 2 (m^2/rad), the slender-wing lift per angle."""
        return math.pi * self.span**2 / 2.0


@dataclass(frozen=True)
class TailFlow:
    """The tail's terms in the oncoming flow and the derivatives' speed scaling (docs/turning.md).

    Each is used only by a formulation that switches it on.
    """

    cross_flow_drag: float = _spec(D.DIMENSIONLESS, 0.0, 3.0)
    reference_speed: float = _spec(D.VELOCITY, 0.05, 5.0)


@dataclass(frozen=True)
class Formulation:
    """One named formulation of the equations: the switches of the one implementation, and its calibration.

    ``paper`` is the paper's model with its errata fixed, ``emulator`` the physics
    the simulator runs (model notes sections 3-5; docs/turning.md).
    """

    fin_local_flow: bool  # the fins' fit takes the local angle of attack, not the fin angle
    fin_rest_drag_in_hull: bool  # the hull's derivatives hold the fins' drag at rest: fins add C_D(a) - C_D(0)
    stabilizer: bool  # the aft horizontal lifting surface
    free_surface: bool  # buoyancy of the submerged share of the hull
    six_dof: bool  # bounded in 6-DOF; without, it runs only with the paper's frozen degrees of freedom
    tail_cross_flow: bool  # resistive cross-flow drag of the tail links and caudal fin
    tail_trailing_edge: bool  # Lighthill's large-amplitude trailing-edge momentum flux
    speed_scaled_derivatives: bool  # linear sway, heave, pitch and yaw derivatives scale with speed


class FormulationName(Enum):
    """The formulations of the parameter set."""

    PAPER = 'paper'
    EMULATOR = 'emulator'


@dataclass(frozen=True)
class Formulations:
    """The paper's model as published (errata fixed) and the emulator's.

    Each has its own calibrated tail link length: the emulator's is the robot's,
    ``tail.link_length`` (what the URDF draws and an identification fits), the
    paper's ``paper_link_length``.
    """

    paper: Formulation
    emulator: Formulation
    paper_link_length: float = _spec(D.LENGTH, 0.02, 1.0)

    def get(self, name: FormulationName) -> Formulation:
        """The formulation called ``name``."""
        return self.paper if name is FormulationName.PAPER else self.emulator


@dataclass(frozen=True)
class Barycenter:
    """Stepper, lead screw and movable weight (section 7)."""

    weight_mass: float = _spec(D.MASS, 0.0, 5.0)
    travel: float = _spec(D.LENGTH, 0.0, 0.5)
    home_position: float = _spec(D.LENGTH, -0.5, 0.5)
    screw_lead: float = _spec(D.LEAD, 1e-4, 0.05)
    step_angle: float = _spec(D.ANGLE, 1e-4, 0.5)
    microsteps: float = _spec(D.DIMENSIONLESS, 1.0, 256.0)
    max_step_rate: float = _spec(D.STEP_RATE, 1.0, 1e6)
    max_step_acceleration: float = _spec(D.STEP_ACCELERATION, 1.0, 1e8)
    update_rate: float = _spec(D.FREQUENCY, 1.0, 10000.0)


@dataclass(frozen=True)
class Gait:
    """The sinusoidal gait law and its command limits (section 6)."""

    amplitudes: tuple[float, float, float] = _spec(D.ANGLE, 0.0, math.pi / 2, size=3)
    phases: tuple[float, float, float] = _spec(D.ANGLE, -2 * math.pi, 2 * math.pi, size=3)
    max_frequency: float = _spec(D.FREQUENCY, 0.0, 10.0)
    max_offset: float = _spec(D.ANGLE, 0.0, math.pi / 4)
    offset_ramp_rate: float = _spec(D.ANGULAR_RATE, 1e-3, 100.0)


@dataclass(frozen=True)
class Servo:
    """A position servo: angle range, slew rate, lag and command rate."""

    angle_limit: float = _spec(D.ANGLE, 0.0, math.pi)
    rate_limit: float = _spec(D.ANGULAR_RATE, 0.0, 100.0)
    time_constant: float = _spec(D.TIME, 0.0, 1.0)
    update_rate: float = _spec(D.FREQUENCY, 1.0, 10000.0)


@dataclass(frozen=True)
class Imu:
    """9-DOF MEMS IMU with on-chip fusion (section 9)."""

    rate: float = _spec(D.FREQUENCY, 1.0, 10000.0)
    accel_range: float = _spec(D.ACCELERATION, 1.0, 1000.0)
    accel_resolution: float = _spec(D.ACCELERATION, 0.0, 1.0)
    accel_noise_density: float = _spec(D.ACCEL_NOISE_DENSITY, 0.0, 1.0)
    accel_bias: float = _spec(D.ACCELERATION, 0.0, 5.0)
    accel_bias_random_walk: float = _spec(D.ACCEL_RANDOM_WALK, 0.0, 1.0)
    gyro_range: float = _spec(D.ANGULAR_RATE, 0.1, 100.0)
    gyro_resolution: float = _spec(D.ANGULAR_RATE, 0.0, 1.0)
    gyro_noise_density: float = _spec(D.GYRO_NOISE_DENSITY, 0.0, 1.0)
    gyro_bias: float = _spec(D.ANGULAR_RATE, 0.0, 1.0)
    gyro_bias_random_walk: float = _spec(D.GYRO_RANDOM_WALK, 0.0, 1.0)
    mag_range: float = _spec(D.MAGNETIC_FLUX_DENSITY, 1e-5, 1e-1)
    mag_resolution: float = _spec(D.MAGNETIC_FLUX_DENSITY, 0.0, 1e-5)
    mag_noise: float = _spec(D.MAGNETIC_FLUX_DENSITY, 0.0, 1e-5)
    orientation_noise: float = _spec(D.ANGLE, 0.0, 0.5)
    latency: float = _spec(D.TIME, 0.0, 1.0)
    x: float = _spec(D.LENGTH, -1.0, 1.0)
    z: float = _spec(D.LENGTH, -0.5, 0.5)


@dataclass(frozen=True)
class DepthSensor:
    """Absolute pressure sensor used as a depth meter (section 9)."""

    rate: float = _spec(D.FREQUENCY, 0.1, 1000.0)
    range_max: float = _spec(D.PRESSURE, 1e5, 1e8)
    resolution: float = _spec(D.PRESSURE, 0.0, 1e4)
    noise: float = _spec(D.PRESSURE, 0.0, 1e4)
    bias: float = _spec(D.PRESSURE, 0.0, 1e5)
    latency: float = _spec(D.TIME, 0.0, 1.0)
    x: float = _spec(D.LENGTH, -1.0, 1.0)
    z: float = _spec(D.LENGTH, -0.5, 0.5)


@dataclass(frozen=True)
class Altimeter:
    """Acoustic echo sounder measuring range to the seabed (section 9)."""

    rate: float = _spec(D.FREQUENCY, 0.1, 1000.0)
    range_min: float = _spec(D.LENGTH, 0.0, 10.0)
    range_max: float = _spec(D.LENGTH, 0.1, 1000.0)
    beam_width: float = _spec(D.ANGLE, 0.0, math.pi)
    resolution: float = _spec(D.LENGTH, 0.0, 1.0)
    noise_fraction: float = _spec(D.DIMENSIONLESS, 0.0, 0.5)
    dropout_probability: float = _spec(D.DIMENSIONLESS, 0.0, 1.0)
    latency: float = _spec(D.TIME, 0.0, 1.0)
    x: float = _spec(D.LENGTH, -1.0, 1.0)
    z: float = _spec(D.LENGTH, -0.5, 0.5)


@dataclass(frozen=True)
class Battery:
    """The Li-Po pack: cells in series, capacity, open-circuit voltage curve, internal resistance."""

    cells: float = _spec(D.DIMENSIONLESS, 1.0, 12.0)
    capacity: float = _spec(D.CHARGE, 36.0, 3.6e6)
    # Open-circuit voltage of one cell at state of charge 0, 0.1, ..., 1.0 (resting, after relaxation).
    cell_ocv: tuple[float, ...] = _spec(D.VOLTAGE, 2.5, 4.35, size=11)
    cell_resistance: float = _spec(D.RESISTANCE, 0.0, 1.0)


@dataclass(frozen=True)
class Electrical:
    """What draws on the battery: the electronics, the servos, the stepper (section 1)."""

    base_load: float = _spec(D.POWER, 0.0, 100.0)
    servo_idle: float = _spec(D.POWER, 0.0, 20.0)
    servo_efficiency: float = _spec(D.DIMENSIONLESS, 0.05, 1.0)
    stepper_moving: float = _spec(D.POWER, 0.0, 100.0)
    stepper_holding: float = _spec(D.POWER, 0.0, 100.0)


@dataclass(frozen=True)
class SharkParameters:
    """The whole parameter set of the robot."""

    rigid_body: RigidBody
    added_mass: AddedMass
    damping: Damping
    restoring: Restoring
    environment: Environment
    tail: Tail
    pectoral_fins: PectoralFins
    stabilizer: Stabilizer
    barycenter: Barycenter
    gait: Gait
    joint_servo: Servo
    fin_servo: Servo
    imu: Imu
    depth_sensor: DepthSensor
    altimeter: Altimeter
    battery: Battery
    electrical: Electrical
    tail_flow: TailFlow
    formulations: Formulations

    def link_length(self, formulation: FormulationName) -> float:
        """The calibrated tail link length (m) of ``formulation``."""
        if formulation is FormulationName.PAPER:
            return self.formulations.paper_link_length
        return self.tail.link_length


T = TypeVar('T')


def _switch_value(key: str, entry: object) -> bool:
    """A ``{value: true|false, source: ...}`` switch."""
    if not isinstance(entry, dict) or set(entry) != {'value', 'source'}:
        raise ParameterError(key, 'expected a mapping with exactly value (true or false) and source')
    if not isinstance(entry['value'], bool):
        raise ParameterError(key, f'expected true or false, got {entry["value"]!r}')
    if not str(entry['source']).strip():
        raise ParameterError(key, 'empty source: say why the switch is set so')
    return bool(entry['value'])


def _entry_value(key: str, entry: object, spec: dict[str, Any]) -> float | tuple[float, ...]:
    """Convert one ``{value, unit, source}`` entry to SI, checking everything."""
    if not isinstance(entry, dict):
        raise ParameterError(key, 'expected a mapping with value, unit and source')
    for required in ('value', 'unit', 'source'):
        if required not in entry:
            raise ParameterError(key, f'missing {required!r}')
    extra = set(entry) - {'value', 'unit', 'source'}
    if extra:
        raise ParameterError(key, f'unknown fields {sorted(extra)}')
    dimension: Dimension = spec['dimension']
    unit = entry['unit']
    try:
        factor = to_si(str(unit), dimension)
    except KeyError:
        msg = f'unknown unit {unit!r}, expected one of {units_of(dimension)}'
        raise ParameterError(key, msg) from None
    except ValueError as err:
        raise ParameterError(key, str(err)) from err
    if not str(entry['source']).strip():
        raise ParameterError(key, 'empty source: say where the number comes from')

    raw = entry['value']
    size: int = spec['size']
    items = raw if isinstance(raw, list) else [raw]
    if size and len(items) != size:
        raise ParameterError(key, f'expected a list of {size} values, got {raw!r}')
    if not size and isinstance(raw, list):
        raise ParameterError(key, f'expected a single value, got {raw!r}')
    values = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise ParameterError(key, f'expected a number, got {item!r}')
        si = float(item) * factor
        if not math.isfinite(si):
            raise ParameterError(key, f'value {item!r} is not finite')
        low, high = spec['low'], spec['high']
        if not low <= si <= high:
            unit_si = dimension.value
            msg = f'value {item} {unit} = {si:g} {unit_si} outside [{low:g}, {high:g}] {unit_si}'
            raise ParameterError(key, msg)
        values.append(si)
    return tuple(values) if size else values[0]


def _build(cls: type[T], data: object, prefix: str) -> T:
    """Build dataclass ``cls`` from a YAML mapping, recursing into groups."""
    if not isinstance(data, dict):
        raise ParameterError(prefix or '<root>', 'expected a mapping')
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cast(Any, cls))}
    unknown = set(data) - set(fields)
    if unknown:
        raise ParameterError(prefix or '<root>', f'unknown keys {sorted(unknown)}')
    kwargs: dict[str, Any] = {}
    for name, fld in fields.items():
        key = f'{prefix}.{name}' if prefix else name
        if name not in data:
            raise ParameterError(key, 'missing')
        hint = hints[name]
        if dataclasses.is_dataclass(hint):
            kwargs[name] = _build(cast(type, hint), data[name], key)
        elif hint is bool:
            kwargs[name] = _switch_value(key, data[name])
        else:
            kwargs[name] = _entry_value(key, data[name], dict(fld.metadata))
    return cls(**kwargs)


def _check_consistency(params: SharkParameters) -> None:
    """Checks across groups that no single range can express."""
    barycenter = params.barycenter
    if abs(barycenter.home_position) > barycenter.travel:
        msg = f'|home_position| must not exceed travel {barycenter.travel:g} m'
        raise ParameterError('barycenter.home_position', msg)
    gait = params.gait
    needed = [gait.max_offset + amp for amp in gait.amplitudes]
    if max(needed) > params.joint_servo.angle_limit:
        msg = (f'{params.joint_servo.angle_limit:g} rad is below the gait peak '
               f'{max(needed):g} rad (max_offset + largest amplitude)')
        raise ParameterError('joint_servo.angle_limit', msg)
    fin = params.pectoral_fins
    for angle in (-fin.fit_angle_limit, 0.0, fin.fit_angle_limit):
        drag = (fin.drag_quadratic * angle + fin.drag_linear) * angle + fin.drag_at_zero
        if drag <= 0.0:
            msg = f'the drag fit is {drag:g} <= 0 at {math.degrees(angle):g} deg inside fit_angle_limit'
            raise ParameterError('pectoral_fins.drag_quadratic', msg)
    if params.rigid_body.hull_width + 2 * fin.span > params.rigid_body.width + 1e-9:
        msg = 'hull_width + 2 span exceeds rigid_body.width'
        raise ParameterError('pectoral_fins.span', msg)


def parameters_from_dict(data: object) -> SharkParameters:
    """Build and validate the parameter set from an already-parsed YAML document."""
    params = _build(SharkParameters, data, '')
    _check_consistency(params)
    return params


def default_parameter_file() -> Path:
    """Path of the robot's parameter file; ``SHARK_PARAMETERS`` overrides it."""
    override = os.environ.get('SHARK_PARAMETERS')
    if override:
        return Path(override)
    return share_directory(PACKAGE, f'config/{DEFAULT_FILE}') / 'config' / DEFAULT_FILE


def _read_yaml(file: Path) -> object:
    try:
        with file.open(encoding='utf-8') as stream:
            return yaml.safe_load(stream)
    except yaml.YAMLError as err:
        raise ParameterError(str(file), f'not valid YAML: {err}') from err


def load_parameters(path: str | os.PathLike[str] | None = None,
                    overlays: Sequence[str | os.PathLike[str]] = ()) -> SharkParameters:
    """Load, convert to SI and validate the parameter file, with overlays merged over it.

    Args:
        path: YAML file; the package's ``config/shark.yaml`` when omitted.
        overlays: Overlay files (:func:`merge_overlay`), merged in order over the base.

    Raises:
        ParameterError: a key is missing or unknown, a unit is wrong, a value is
            out of range; the message starts with the dotted key.

    """
    file = Path(path) if path is not None else default_parameter_file()
    data = _read_yaml(file)
    for overlay in overlays:
        data = merge_overlay(data, _read_yaml(Path(overlay)), str(overlay))
    return parameters_from_dict(data)


# An overlay's own section, not a parameter: who made it, from what, how well it fits.
PROVENANCE = 'provenance'


def is_overlay(data: object) -> bool:
    """Whether a parsed YAML document is an overlay (it has a ``provenance`` section)."""
    return isinstance(data, dict) and PROVENANCE in data


def merge_overlay(base: object, overlay: object, origin: str = 'overlay') -> dict[str, Any]:
    """``base`` (a parsed parameter file) with the entries of ``overlay`` put in their place.

    An overlay is a parameter file holding only some entries, each a whole
    ``{value, unit, source}`` entry, plus an optional ``provenance`` mapping that is
    kept with the result for the record and never read as a parameter. Every entry
    must name a key the base has, so a misspelt coefficient is an error rather than
    a silent no-op. The result is validated only when built (:func:`parameters_from_dict`).

    Raises:
        ParameterError: the overlay is not a mapping, or names a key the base lacks
            (the message names the dotted key and the overlay).

    """
    if not isinstance(base, dict):
        raise ParameterError('<root>', 'expected a mapping')
    if not isinstance(overlay, dict):
        raise ParameterError(origin, 'an overlay must be a mapping of parameter groups')
    merged: dict[str, Any] = copy.deepcopy(base)
    merged.pop(PROVENANCE, None)

    def put(target: dict[str, Any], node: dict[str, Any], prefix: str) -> None:
        for name, child in node.items():
            key = f'{prefix}.{name}' if prefix else str(name)
            if name not in target:
                raise ParameterError(key, f'unknown key in {origin}: the base parameter set has no such entry')
            if isinstance(child, dict) and 'value' in child:
                target[name] = copy.deepcopy(child)
            elif isinstance(child, dict) and isinstance(target[name], dict) and 'value' not in target[name]:
                put(target[name], child, key)
            else:
                raise ParameterError(key, f'in {origin}: expected a {{value, unit, source}} entry or a group')

    put(merged, {k: v for k, v in overlay.items() if k != PROVENANCE}, '')
    return merged


def load_parameter_files(paths: Sequence[str | os.PathLike[str]]) -> SharkParameters:
    """The parameter set of ``--robot-parameters BASE [OVERLAY...]``.

    The first file is the base unless it is itself an overlay, in which case the
    packaged (or ``SHARK_PARAMETERS``) base goes underneath; every later file is
    merged over it in order. No file at all gives the packaged set.
    """
    if not paths:
        return load_parameters()
    first = Path(paths[0])
    if is_overlay(_read_yaml(first)):
        return load_parameters(None, [first, *paths[1:]])
    return load_parameters(first, paths[1:])


def add_robot_parameters_argument(parser: argparse.ArgumentParser) -> None:
    """``--robot-parameters BASE [OVERLAY...]`` (alias ``--params``), read with :func:`load_parameter_files`."""
    parser.add_argument('--robot-parameters', '--params', dest='params', type=Path, nargs='+', default=[],
                        metavar='FILE', help='robot parameter file, then overlays merged over it in order (an '
                        'overlay alone goes over the packaged set); default: the packaged set')


# The nodes' ``robot_parameters`` string parameter, described once for all of them.
ROBOT_PARAMETERS_DESCRIPTION = (
    'robot parameter files separated by ":" (os.pathsep, as in ROS_PACKAGE_PATH): a base file, then overlays '
    'merged over it in order (shark-identify writes them); an overlay alone goes over the packaged set; '
    'empty: the packaged set')


def load_parameter_string(text: str) -> SharkParameters:
    """The parameter set a node's ``robot_parameters`` string names (:func:`split_parameter_paths`)."""
    return load_parameter_files(split_parameter_paths(text))


def split_parameter_paths(text: str) -> list[str]:
    """The files of a node's ``robot_parameters`` string: paths separated by ``os.pathsep``.

    ``':'`` on Linux, as in ``ROS_PACKAGE_PATH`` or ``AMENT_PREFIX_PATH``, so
    ``robot_parameters:=base.yaml:overlay.yaml``; empty parts are skipped and an
    empty string means the packaged set.
    """
    return [part for part in text.split(os.pathsep) if part.strip()]


def sources(path: str | os.PathLike[str] | None = None) -> dict[str, str]:
    """Map each dotted key of the parameter file to its stated source."""
    file = Path(path) if path is not None else default_parameter_file()
    with file.open(encoding='utf-8') as stream:
        data = yaml.safe_load(stream)

    found: dict[str, str] = {}

    def walk(node: object, prefix: str) -> None:
        if isinstance(node, dict) and 'source' in node and 'value' in node:
            found[prefix] = str(node['source'])
        elif isinstance(node, dict):
            for name, child in node.items():
                walk(child, f'{prefix}.{name}' if prefix else str(name))

    walk(data, '')
    return found
