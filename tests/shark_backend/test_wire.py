"""What a real ROS 2 graph sees on the wire, read with raw cyclonedds and decoded by rosbags.

The simulator runs as its own process; this test is a bare DDS participant: it finds
the writers through DDS's builtin discovery topics and decodes their raw samples
with rosbags' CDR deserializer, not with the backend's code.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import pytest
from cyclonedds._clayer import ddspy_take
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsParticipant,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import InstanceState, SampleState, ViewState
from cyclonedds.domain import DomainParticipant
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from rosbags.typesys import Stores, get_typestore

from shark_backend.dds.messages import idl_struct  # Cyclone needs a registered type; decoding is rosbags'
from tests.integration.probe import write_params

pytestmark = pytest.mark.slow

ANY = SampleState.Any | ViewState.Any | InstanceState.Any
JAZZY = get_typestore(Stores.ROS2_JAZZY)
EXPECTED = {  # topic: (DDS type name, published hash on Jazzy)
    'rt/imu/data': ('sensor_msgs::msg::dds_::Imu_', JAZZY.hash_rihs01('sensor_msgs/msg/Imu')),
    'rt/depth/pressure': ('sensor_msgs::msg::dds_::FluidPressure_', JAZZY.hash_rihs01('sensor_msgs/msg/FluidPressure')),
    'rt/odom': ('nav_msgs::msg::dds_::Odometry_', JAZZY.hash_rihs01('nav_msgs/msg/Odometry')),
    'rt/tf': ('tf2_msgs::msg::dds_::TFMessage_', JAZZY.hash_rihs01('tf2_msgs/msg/TFMessage')),
    'rt/rosout': ('rcl_interfaces::msg::dds_::Log_', JAZZY.hash_rihs01('rcl_interfaces/msg/Log')),
    # rosidl hashes char as uint8; this is Jazzy's published value (ros2-wire notes).
    'ros_discovery_info': ('rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_',
                           'RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e'),
}


@pytest.fixture(scope='module')
def wire(dds_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[DomainParticipant]:
    domain = int(dds_env['ROS_DOMAIN_ID']) + 2
    env = {**dds_env, 'ROS_DOMAIN_ID': str(domain)}
    params = write_params(tmp_path_factory.mktemp('wire') / 'params.yaml')
    process = subprocess.Popen([sys.executable, '-m', 'shark_sim.sim_node', '--ros-args', '--params-file',
                                str(params), '-r', '__ns:=/'], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    participant = DomainParticipant(domain)
    try:
        yield participant
    finally:
        process.send_signal(2)
        process.communicate(timeout=10)
        assert process.returncode == 0


def publications(participant: DomainParticipant, seconds: float = 10.0) -> dict[str, Any]:
    reader = BuiltinDataReader(participant, BuiltinTopicDcpsPublication)
    found: dict[str, Any] = {}
    end = time.monotonic() + seconds
    while time.monotonic() < end and not set(EXPECTED) <= set(found):
        for sample in reader.take(N=100):
            found[sample.topic_name] = sample
        time.sleep(0.05)
    return found


def raw_samples(participant: DomainParticipant, topic: str, typename: str, qos: Qos, count: int) -> list[bytes]:
    reader = DataReader(participant, Topic(participant, topic, idl_struct(typename)), qos)
    data: list[bytes] = []
    end = time.monotonic() + 10.0
    while len(data) < count and time.monotonic() < end:
        got = ddspy_take(reader._ref, ANY, 16)
        data += [raw for raw, info in got if info.valid_data]
        time.sleep(0.02)
    return data


def test_topic_and_type_names_and_typehash(wire: DomainParticipant) -> None:
    found = publications(wire)
    for topic, (type_name, type_hash) in EXPECTED.items():
        assert topic in found, sorted(found)
        pub = found[topic]
        assert pub.type_name == type_name
        assert pub.qos[Policy.Userdata].data == f'typehash={type_hash};'.encode()


def test_samples_decode_with_rosbags(wire: DomainParticipant) -> None:
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
    for data in raw_samples(wire, 'rt/imu/data', 'sensor_msgs/msg/Imu', sensor, 5):
        assert data[:4] == b'\x00\x01\x00\x00', 'XCDR1 little endian'
        msg = JAZZY.deserialize_cdr(data, 'sensor_msgs/msg/Imu')
        assert msg.header.frame_id == 'imu_link'
        assert 9.3 < msg.linear_acceleration.z < 10.3
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    for data in raw_samples(wire, 'rt/odom', 'nav_msgs/msg/Odometry', reliable, 3):
        msg = JAZZY.deserialize_cdr(data, 'nav_msgs/msg/Odometry')
        assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
        assert msg.pose.pose.position.z == pytest.approx(-10.0, abs=0.5), 'ENU: 10 m deep is z = -10'


def test_discovery_info_names_the_node(wire: DomainParticipant) -> None:
    participants = BuiltinDataReader(wire, BuiltinTopicDcpsParticipant)
    time.sleep(1.0)
    remote = {p.key.bytes for p in participants.take(N=100)} - {wire.guid.bytes}
    found = publications(wire)
    qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
    reader = DataReader(wire, Topic(wire, 'ros_discovery_info', idl_struct(
        'rmw_dds_common/msg/ParticipantEntitiesInfo')), qos)
    # The participant republishes its sample after every change while the node builds itself:
    # take the one naming the node that stays the latest for a second (the node complete).
    info = None
    end = time.monotonic() + 15.0
    last_change = time.monotonic()
    while time.monotonic() < end and (info is None or time.monotonic() - last_change < 1.0):
        for raw, sample_info in ddspy_take(reader._ref, ANY, 16):
            if sample_info.valid_data:
                decoded = JAZZY.deserialize_cdr(raw, 'rmw_dds_common/msg/ParticipantEntitiesInfo')
                if any(n.node_name == 'sim_node' for n in decoded.node_entities_info_seq):
                    info = decoded
                    last_change = time.monotonic()
        time.sleep(0.05)
    assert info is not None, 'a ros_discovery_info sample naming sim_node'
    assert bytes(info.gid.data) in remote, 'gid is the participant GUID'
    (node,) = [n for n in info.node_entities_info_seq if n.node_name == 'sim_node']
    assert node.node_namespace == '/'
    writers = {bytes(g.data) for g in node.writer_gid_seq}
    assert found['rt/imu/data'].key.bytes in writers
    assert found['rt/odom'].key.bytes in writers
    # The node's readers are every reader its participant offers: its subscriptions and the
    # request readers of its services (rclpy's six parameter services).
    readers: dict[str, str] = {}
    subscriptions = BuiltinDataReader(wire, BuiltinTopicDcpsSubscription)
    end = time.monotonic() + 10.0
    while time.monotonic() < end and len(readers) < len(node.reader_gid_seq):
        readers.update({s.key.bytes.hex(): s.topic_name for s in subscriptions.take(N=100)
                        if s.participant_key.bytes == bytes(info.gid.data)})
        time.sleep(0.05)
    assert {bytes(g.data).hex() for g in node.reader_gid_seq} == set(readers)
    topics = set(readers.values())
    assert {'rt/tail/setpoint', 'rt/fins/setpoint', 'rt/barycenter/state'} <= topics
    assert {f'rq/sim_node/{s}Request' for s in ('list_parameters', 'get_parameters', 'set_parameters',
                                                 'set_parameters_atomically', 'describe_parameters',
                                                 'get_parameter_types')} <= topics



def test_samples_end_in_zeros_to_a_whole_word(wire: DomainParticipant) -> None:
    # As rmw_cyclonedds sends them: a payload that ends mid-word is padded with zeros, not with what memory
    # held after it, so that the same message has the same bytes in every run (and every bag).
    from shark_types import typestore

    store = typestore()
    latched = Qos(Policy.Reliability.Reliable(0), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
    reliable = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(10))
    samples = [('shark_interfaces/msg/FailsafeStatus', data) for data in raw_samples(
        wire, 'rt/failsafe/status', 'shark_interfaces/msg/FailsafeStatus', latched, 1)]
    samples += [('sensor_msgs/msg/BatteryState', data) for data in raw_samples(
        wire, 'rt/battery/state', 'sensor_msgs/msg/BatteryState', reliable, 2)]
    assert len(samples) >= 3
    for typename, data in samples:
        exact = len(bytes(store.serialize_cdr(store.deserialize_cdr(data, typename), typename)))
        assert exact % 4 != 0, f'{typename}: a payload that ends mid-word'
        assert len(data) % 4 == 0
        assert data[exact:] == bytes(len(data) - exact), f'{typename}: {data[exact:].hex()} after the payload'
