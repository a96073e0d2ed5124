"""Units accepted in the parameter file, by physical dimension.

Every value in ``config/shark.yaml`` carries its unit; the loader converts it to
SI with the factor below and refuses a unit that does not belong to the field's
dimension (a length given in ``deg``, say).
"""

from __future__ import annotations

import math
from enum import Enum


class Dimension(Enum):
    """Physical dimension of a parameter; the value is its SI unit."""

    DIMENSIONLESS = '1'
    PER_RAD = '1/rad'
    PER_RAD2 = '1/rad^2'
    LENGTH = 'm'
    AREA = 'm^2'
    MASS = 'kg'
    INERTIA = 'kg m^2'
    DENSITY = 'kg/m^3'
    LINEAR_DAMPING = 'kg/s'
    QUADRATIC_DAMPING = 'kg/m'
    ROTATIONAL_LINEAR_DAMPING = 'kg m^2/s'
    ROTATIONAL_QUADRATIC_DAMPING = 'kg m^2/rad'
    ANGLE = 'rad'
    ANGULAR_RATE = 'rad/s'
    FREQUENCY = 'Hz'
    TIME = 's'
    VELOCITY = 'm/s'
    ACCELERATION = 'm/s^2'
    PRESSURE = 'Pa'
    MAGNETIC_FLUX_DENSITY = 'T'
    ACCEL_NOISE_DENSITY = 'm/s^2/sqrt(Hz)'
    GYRO_NOISE_DENSITY = 'rad/s/sqrt(Hz)'
    ACCEL_RANDOM_WALK = 'm/s^3/sqrt(Hz)'
    GYRO_RANDOM_WALK = 'rad/s^2/sqrt(Hz)'
    LEAD = 'm/rev'
    STEP_RATE = 'steps/s'
    STEP_ACCELERATION = 'steps/s^2'
    CHARGE = 'C'
    VOLTAGE = 'V'
    RESISTANCE = 'ohm'
    POWER = 'W'


_DEG = math.pi / 180.0

# unit string -> (dimension, factor to SI)
UNITS: dict[str, tuple[Dimension, float]] = {
    '1': (Dimension.DIMENSIONLESS, 1.0),
    '1/rad': (Dimension.PER_RAD, 1.0),
    '1/rad^2': (Dimension.PER_RAD2, 1.0),
    'm': (Dimension.LENGTH, 1.0),
    'cm': (Dimension.LENGTH, 1e-2),
    'mm': (Dimension.LENGTH, 1e-3),
    'm^2': (Dimension.AREA, 1.0),
    'kg': (Dimension.MASS, 1.0),
    'g': (Dimension.MASS, 1e-3),
    'kg m^2': (Dimension.INERTIA, 1.0),
    'kg/m^3': (Dimension.DENSITY, 1.0),
    'kg/s': (Dimension.LINEAR_DAMPING, 1.0),
    'kg/m': (Dimension.QUADRATIC_DAMPING, 1.0),
    'kg m^2/s': (Dimension.ROTATIONAL_LINEAR_DAMPING, 1.0),
    'kg m^2/rad': (Dimension.ROTATIONAL_QUADRATIC_DAMPING, 1.0),
    'rad': (Dimension.ANGLE, 1.0),
    'deg': (Dimension.ANGLE, _DEG),
    'rad/s': (Dimension.ANGULAR_RATE, 1.0),
    'deg/s': (Dimension.ANGULAR_RATE, _DEG),
    'Hz': (Dimension.FREQUENCY, 1.0),
    's': (Dimension.TIME, 1.0),
    'ms': (Dimension.TIME, 1e-3),
    'm/s': (Dimension.VELOCITY, 1.0),
    'm/s^2': (Dimension.ACCELERATION, 1.0),
    'Pa': (Dimension.PRESSURE, 1.0),
    'mbar': (Dimension.PRESSURE, 100.0),
    'bar': (Dimension.PRESSURE, 1e5),
    'T': (Dimension.MAGNETIC_FLUX_DENSITY, 1.0),
    'uT': (Dimension.MAGNETIC_FLUX_DENSITY, 1e-6),
    'm/s^2/sqrt(Hz)': (Dimension.ACCEL_NOISE_DENSITY, 1.0),
    'ug/sqrt(Hz)': (Dimension.ACCEL_NOISE_DENSITY, 9.80665e-6),
    'rad/s/sqrt(Hz)': (Dimension.GYRO_NOISE_DENSITY, 1.0),
    'deg/s/sqrt(Hz)': (Dimension.GYRO_NOISE_DENSITY, _DEG),
    'm/s^3/sqrt(Hz)': (Dimension.ACCEL_RANDOM_WALK, 1.0),
    'rad/s^2/sqrt(Hz)': (Dimension.GYRO_RANDOM_WALK, 1.0),
    'deg/s^2/sqrt(Hz)': (Dimension.GYRO_RANDOM_WALK, _DEG),
    'm/rev': (Dimension.LEAD, 1.0),
    'mm/rev': (Dimension.LEAD, 1e-3),
    'steps/s': (Dimension.STEP_RATE, 1.0),
    'steps/s^2': (Dimension.STEP_ACCELERATION, 1.0),
    'C': (Dimension.CHARGE, 1.0),
    'A h': (Dimension.CHARGE, 3600.0),
    'mAh': (Dimension.CHARGE, 3.6),
    'V': (Dimension.VOLTAGE, 1.0),
    'ohm': (Dimension.RESISTANCE, 1.0),
    'mohm': (Dimension.RESISTANCE, 1e-3),
    'W': (Dimension.POWER, 1.0),
    'mW': (Dimension.POWER, 1e-3),
}


def to_si(unit: str, dimension: Dimension) -> float:
    """Return the factor that converts ``unit`` to the SI unit of ``dimension``.

    Raises:
        KeyError: ``unit`` is unknown.
        ValueError: ``unit`` belongs to another dimension.

    """
    unit_dimension, factor = UNITS[unit]
    if unit_dimension is not dimension:
        msg = f'unit {unit!r} is a {unit_dimension.name.lower()}, expected {dimension.value!r}'
        raise ValueError(msg)
    return factor


def units_of(dimension: Dimension) -> list[str]:
    """List the unit strings accepted for ``dimension``."""
    return [unit for unit, (dim, _) in UNITS.items() if dim is dimension]
