"""The DDS backend's generated CDR codecs against rosbags' serializer, for every type in the store."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from shark_backend.dds import cdr
from shark_backend.dds import messages as m
from shark_types import typestore

_RANGES = {'int8': (-128, 127), 'byte': (-128, 127), 'uint8': (0, 255), 'char': (0, 255),
           'int16': (-2**15, 2**15 - 1), 'uint16': (0, 2**16 - 1), 'int32': (-2**31, 2**31 - 1),
           'uint32': (0, 2**32 - 1), 'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1)}
_LETTERS = list('az_é漢')  # one to three bytes each in UTF-8, so strings end at every phase of a word


def random_value(node: tuple[int, Any], rng: np.random.Generator) -> object:
    """A value of field ``node`` (rosbags' field definition) as rosbags' classes hold it: sequences of 0 to 3."""
    kind, detail = node
    store = typestore()
    if kind == 1:
        base = detail[0]
        if base == 'string':
            return ''.join(rng.choice(_LETTERS, int(rng.integers(0, 6))))
        if base == 'bool':
            return bool(rng.integers(2))
        if base == 'float32':
            return float(np.float32(rng.normal()))
        if base == 'float64':
            return float(rng.normal())
        low, high = _RANGES[base]
        return int(rng.integers(low, high, endpoint=True, dtype=np.uint64 if base == 'uint64' else np.int64))
    if kind == 2:
        return store.get_msgdef(detail).cls(*[random_value(inner, rng) for _, inner in store.fielddefs[detail][1]])
    element, length = detail
    count = int(rng.integers(0, 4)) if kind == 4 else length
    if element[0] == 1 and element[1][0] != 'string':
        return np.array([random_value(element, rng) for _ in range(count)], dtype=cdr._DTYPES[element[1][0]])
    return [random_value(element, rng) for _ in range(count)]


def assert_same(mine: object, theirs: object, where: str) -> None:
    """Equal values of equal types, arrays with equal dtypes, field by field."""
    if isinstance(theirs, np.ndarray):
        assert isinstance(mine, np.ndarray), where
        assert mine.dtype == theirs.dtype, where
        np.testing.assert_array_equal(mine, theirs, err_msg=where)
    elif hasattr(theirs, '__dataclass_fields__'):
        assert type(mine) is type(theirs), where
        for name in theirs.__dataclass_fields__:
            assert_same(getattr(mine, name), getattr(theirs, name), f'{where}.{name}')
    elif isinstance(theirs, list):
        assert isinstance(mine, list), where
        for index, (a, b) in enumerate(zip(mine, theirs, strict=True)):
            assert_same(a, b, f'{where}[{index}]')
    else:
        assert type(mine) is type(theirs), where
        assert mine == theirs, where


# Every message type of the store, and the parts of the backend's services (which it registers there).
ALL_TYPES = sorted({*typestore().fielddefs, *m._service_definitions()})


@pytest.mark.parametrize('typename', ALL_TYPES)
def test_bytes_and_messages_are_rosbags_for_every_type(typename: str) -> None:
    store, codec = typestore(), cdr.codec(typename)
    rng = np.random.default_rng(sum(typename.encode()))
    for _ in range(8):
        message = random_value((2, typename), rng)
        theirs = bytes(store.serialize_cdr(message, typename))
        assert codec.encode(message) == theirs
        assert_same(codec.decode(theirs), store.deserialize_cdr(theirs, typename), typename)


def test_numeric_arrays_may_be_lists_or_bytes_and_the_message_is_left_as_it_was() -> None:
    joints = m.message_class('sensor_msgs/msg/JointState')(name=['a'], position=[0.5], velocity=b'\x00' * 8)
    data = m.serialize(joints, 'sensor_msgs/msg/JointState')
    assert joints.position == [0.5]
    assert joints.velocity == b'\x00' * 8
    back = m.deserialize(data, 'sensor_msgs/msg/JointState')
    np.testing.assert_array_equal(back.position, [0.5])
    np.testing.assert_array_equal(back.velocity, [0.0])


def test_a_fixed_array_of_the_wrong_length_names_the_field() -> None:
    imu = m.message_class('sensor_msgs/msg/Imu')()
    imu.orientation_covariance = [0.0] * 8
    with pytest.raises(m.MessageTypeError, match=r'Imu.orientation_covariance: 9 elements expected, got 8'):
        m.serialize(imu, 'sensor_msgs/msg/Imu')


def test_every_truncation_is_refused_not_misread() -> None:
    joints = m.message_class('sensor_msgs/msg/JointState')(name=['tail_joint_1', 'b'], position=[0.1, 0.2])
    data = m.serialize(joints, 'sensor_msgs/msg/JointState')
    for end in range(4, len(data) - 3):  # the last 3 bytes may be a word's padding
        with pytest.raises(m.MessageTypeError, match='cannot deserialize a sensor_msgs/msg/JointState'):
            m.deserialize(data[:end], 'sensor_msgs/msg/JointState')
    with pytest.raises(m.MessageTypeError, match='bytes after the end of the message'):
        m.deserialize(data + bytes(8), 'sensor_msgs/msg/JointState')


def test_a_string_without_its_nul_and_a_count_beyond_the_data_are_refused() -> None:
    text = bytearray(m.serialize(m.message_class('std_msgs/msg/String')(data='abc'), 'std_msgs/msg/String'))
    text[-1] = ord('d')
    with pytest.raises(m.MessageTypeError, match=r'String.data: a string of 4 bytes with its NUL expected'):
        m.deserialize(bytes(text), 'std_msgs/msg/String')
    many = bytearray(m.serialize(m.message_class('std_msgs/msg/Float64MultiArray')(), 'std_msgs/msg/Float64MultiArray'))
    many[-4:] = (10**9).to_bytes(4, 'little')  # a billion doubles claimed, none there
    with pytest.raises(m.MessageTypeError, match=r'Float64MultiArray.data: 8000000000 bytes needed, 0 left'):
        m.deserialize(bytes(many), 'std_msgs/msg/Float64MultiArray')
