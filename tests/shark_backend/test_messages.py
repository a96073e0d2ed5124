"""Message classes, CDR and type hashes of the DDS backend."""

from __future__ import annotations

import numpy as np
import pytest

from shark_backend.dds import messages as m


def to_idl(obj: object, typename: str) -> object:
    """The same message as a cyclonedds IdlStruct, built field by field."""
    struct = m.idl_struct(typename)
    fields = {}
    for name, (kind, detail) in m._fields(typename):
        value = getattr(obj, name)
        if kind == 2:
            fields[name] = to_idl(value, detail)
        else:
            fields[name] = value.tolist() if isinstance(value, np.ndarray) else value
    return struct(**fields)


def test_defaults_and_attribute_assignment() -> None:
    imu = m.message_class('sensor_msgs/msg/Imu')()
    assert imu.header.frame_id == ''
    assert imu.orientation_covariance.shape == (9,)
    imu.header.stamp.sec = 3
    imu.linear_acceleration.z = 9.81
    assert imu.linear_acceleration.z == 9.81
    with pytest.raises(TypeError, match='no fields'):
        m.message_class('std_msgs/msg/String')(text='x')


def test_cdr_is_cyclonedds_xcdr1() -> None:
    imu = m.message_class('sensor_msgs/msg/Imu')()
    imu.header.frame_id = 'imu_link'
    imu.orientation.w = 1.0
    imu.angular_velocity_covariance = [0.5] * 9  # a list, as rosidl accepts
    data = m.serialize(imu, 'sensor_msgs/msg/Imu')
    assert data[:4] == b'\x00\x01\x00\x00'
    assert data == bytes(to_idl(imu, 'sensor_msgs/msg/Imu').serialize())  # type: ignore[attr-defined]


def test_round_trip() -> None:
    joints = m.message_class('sensor_msgs/msg/JointState')(name=['a', 'b'], position=[0.1, -0.2])
    back = m.deserialize(m.serialize(joints, 'sensor_msgs/msg/JointState'), 'sensor_msgs/msg/JointState')
    assert list(back.name) == ['a', 'b']
    np.testing.assert_array_equal(back.position, [0.1, -0.2])
    assert joints == back


def test_project_messages_are_registered() -> None:
    command = m.message_class('shark_interfaces/msg/GaitCommand')(frequency=1.0, enable=True)
    data = m.serialize(command, 'shark_interfaces/msg/GaitCommand')
    assert m.deserialize(data, 'shark_interfaces/msg/GaitCommand').frequency == 1.0
    assert m.dds_type_name('shark_interfaces/msg/GaitCommand') == 'shark_interfaces::msg::dds_::GaitCommand_'


def test_type_hashes_match_jazzy() -> None:
    # Published by Jazzy (ros2-wire notes): String, and ParticipantEntitiesInfo with char hashed as uint8.
    assert m.type_hash('std_msgs/msg/String') == \
        'RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18'
    assert m.type_hash('rmw_dds_common/msg/ParticipantEntitiesInfo') == \
        'RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e'
    assert m.type_hash('rmw_dds_common/msg/ParticipantEntitiesInfo') != \
        m.typestore().hash_rihs01('rmw_dds_common/msg/ParticipantEntitiesInfo')


def test_bad_messages_raise_a_clear_error() -> None:
    imu = m.message_class('sensor_msgs/msg/Imu')()
    imu.header = 'not a header'
    with pytest.raises(m.MessageTypeError, match='cannot serialize a sensor_msgs/msg/Imu'):
        m.serialize(imu, 'sensor_msgs/msg/Imu')
    with pytest.raises(m.MessageTypeError, match='unknown message type'):
        m.message_class('nope_msgs/msg/Nothing')
    with pytest.raises(m.MessageTypeError, match='cannot deserialize'):
        m.deserialize(b'\x00\x01\x00\x00\x01', 'sensor_msgs/msg/Imu')


def test_a_payload_goes_out_padded_with_zeros_to_a_whole_word() -> None:
    # As rmw_cyclonedds pads every sample: Cyclone sends whole 4-byte words, and the bytes past a payload's
    # end were whatever memory held (a bag's /battery/state ended in '.su' in one run, in zeros in the next).
    from shark_backend.dds.messages import padded

    for size in range(4, 13):
        payload = bytes(range(1, size + 1))
        out = padded(payload)
        assert len(out) % 4 == 0
        assert len(out) - size < 4
        assert out[:size] == payload
        assert out[size:] == bytes(len(out) - size)
    aligned = bytes(8)
    assert padded(aligned) is aligned, 'a whole number of words goes out as it is, uncopied'
