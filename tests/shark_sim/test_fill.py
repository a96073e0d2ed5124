"""The compiled stores into preallocated messages are the Python writer's and stamp's, byte for byte."""

from __future__ import annotations

import numpy as np
import pytest

from shark_sim.fill import stamp_into, write_into
from shark_types.wire import Template


def _imu() -> Template:
    return Template('sensor_msgs/msg/Imu', {'header.frame_id': 'imu_link'})


@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 1_000_000_000, 1_766_550_000_123_456_789, -1, -1_500_000_000,
                                (2**31 - 1) * 1_000_000_000 + 999_999_999, -(2**31) * 1_000_000_000])
def test_a_compiled_stamp_is_the_templates(ns: int) -> None:
    reference, compiled = _imu(), _imu()
    reference.stamp(ns)
    stamp_into(*compiled.stamp_words(), ns)
    assert compiled.payload() == reference.payload()


@pytest.mark.parametrize('ns', [2**31 * 1_000_000_000, -(2**31) * 1_000_000_000 - 1])
def test_a_stamp_beyond_int32_seconds_is_refused_as_struct_refuses_it(ns: int) -> None:
    template = _imu()
    before = template.payload()
    with pytest.raises(ValueError, match='int32'):
        stamp_into(*template.stamp_words(), ns)
    assert template.payload() == before, 'nothing written'


def test_compiled_numbers_are_the_writers() -> None:
    reference, compiled = _imu(), _imu()
    paths = ['angular_velocity.x', 'linear_acceleration.z', 'orientation.w', 'orientation_covariance']
    values = np.random.default_rng(2).normal(size=3 + 12)  # three before the first of the 12 numbers
    reference.writer(paths)(values[3:])
    writer = compiled.writer(paths)
    write_into(writer.target, writer.index, values, 3)
    assert compiled.payload() == reference.payload()
