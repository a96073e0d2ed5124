"""``ros2 param`` against a real node process, from a bare cyclonedds participant.

gait_node runs as its own process on the DDS backend. This test is a raw cyclonedds
participant that speaks services as rmw_cyclonedds_cpp (Jazzy) does, written from
its rmw_node.cpp and serdata.cpp, not from the backend's code:

- requests on ``rq/<service>Request``, replies on ``rr/<service>Reply``, types
  ``rcl_interfaces::srv::dds_::<Name>_Request_`` / ``_Response_``;
- every sample is the body preceded by ``cdds_request_header_t`` (uint64 ``guid``,
  the client's id; int64 ``seq``), which the server echoes; a client keeps the
  replies carrying its own guid;
- the client names itself ``clientid=...;`` in the USER_DATA of its writer and
  reader, and sees a server once a matched request reader and a matched reply
  writer carry the same ``serviceid=...;``.

The IDL types below are this test's own, with the header as rmw_cyclonedds
serializes it in the same CDR stream.
"""

# No `from __future__ import annotations` here: cyclonedds reads the IdlStruct annotations as objects.

import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import byte, float64, int32, int64, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

pytestmark = pytest.mark.slow

PARAMETERS_QOS = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000),
                     Policy.Durability.Volatile, Policy.DataRepresentation(use_cdrv0_representation=True))
DOUBLE = 3
STRING = 4


@dataclass
class ParameterValue(IdlStruct, typename='rcl_interfaces::msg::dds_::ParameterValue_'):
    type: uint8 = 0
    bool_value: bool = False
    integer_value: int64 = 0
    double_value: float64 = 0.0
    string_value: str = ''
    byte_array_value: sequence[byte] = field(default_factory=list)
    bool_array_value: sequence[bool] = field(default_factory=list)
    integer_array_value: sequence[int64] = field(default_factory=list)
    double_array_value: sequence[float64] = field(default_factory=list)
    string_array_value: sequence[str] = field(default_factory=list)


@dataclass
class Parameter(IdlStruct, typename='rcl_interfaces::msg::dds_::Parameter_'):
    name: str
    value: ParameterValue


@dataclass
class SetParametersResult(IdlStruct, typename='rcl_interfaces::msg::dds_::SetParametersResult_'):
    successful: bool
    reason: str


@dataclass
class ListParametersResult(IdlStruct, typename='rcl_interfaces::msg::dds_::ListParametersResult_'):
    names: sequence[str]
    prefixes: sequence[str]


@dataclass
class TimeMsg(IdlStruct, typename='builtin_interfaces::msg::dds_::Time_'):
    sec: int32
    nanosec: uint32


@dataclass
class ParameterEvent(IdlStruct, typename='rcl_interfaces::msg::dds_::ParameterEvent_'):
    stamp: TimeMsg
    node: str
    new_parameters: sequence[Parameter]
    changed_parameters: sequence[Parameter]
    deleted_parameters: sequence[Parameter]


# Requests and replies: cdds_request_header_t, then the body's fields.
@dataclass
class ListRequest(IdlStruct, typename='rcl_interfaces::srv::dds_::ListParameters_Request_'):
    guid: uint64
    seq: int64
    prefixes: sequence[str]
    depth: uint64


@dataclass
class ListResponse(IdlStruct, typename='rcl_interfaces::srv::dds_::ListParameters_Response_'):
    guid: uint64
    seq: int64
    result: ListParametersResult


@dataclass
class GetRequest(IdlStruct, typename='rcl_interfaces::srv::dds_::GetParameters_Request_'):
    guid: uint64
    seq: int64
    names: sequence[str]


@dataclass
class GetResponse(IdlStruct, typename='rcl_interfaces::srv::dds_::GetParameters_Response_'):
    guid: uint64
    seq: int64
    values: sequence[ParameterValue]


@dataclass
class SetRequest(IdlStruct, typename='rcl_interfaces::srv::dds_::SetParameters_Request_'):
    guid: uint64
    seq: int64
    parameters: sequence[Parameter]


@dataclass
class SetResponse(IdlStruct, typename='rcl_interfaces::srv::dds_::SetParameters_Response_'):
    guid: uint64
    seq: int64
    results: sequence[SetParametersResult]


def user_data_value(qos: Qos, key: str) -> str | None:
    """rmw_cyclonedds' get_user_data_key: ``key=value;`` pairs."""
    if Policy.Userdata not in qos:
        return None
    for pair in qos[Policy.Userdata].data.decode().split(';'):
        name, _, value = pair.partition('=')
        if name == key:
            return value
    return None


class RawClient:
    """One service client, as rmw_cyclonedds_cpp's rmw_create_client builds it."""

    counter = 0

    def __init__(self, participant: DomainParticipant, service: str, request: type, response: type) -> None:
        RawClient.counter += 1
        # get_unique_csid: the participant's GUID prefix, then a big-endian counter; csid_to_string.
        ident = participant.guid.bytes[:12] + RawClient.counter.to_bytes(4, 'big')
        clientid = f'{ident[0]:2x}' + ''.join(f'.{b:x}' for b in ident[1:])
        qos = Qos(*PARAMETERS_QOS, Policy.Userdata(f'clientid={clientid};'.encode()))
        self.writer = DataWriter(participant, Topic(participant, f'rq{service}Request', request), qos)
        self.reader = DataReader(participant, Topic(participant, f'rr{service}Reply', response), qos)
        self.request = request
        # rmw_send_request: the header's guid is the request writer's instance handle.
        self.guid = self.writer.get_instance_handle() & 0xFFFF_FFFF_FFFF_FFFF
        self.seq = 0

    def server_available(self) -> bool:
        """check_for_service_reader_writer: a request reader and a reply writer with one serviceid."""
        services = {user_data_value(self.writer.get_matched_subscription_data(h).qos, 'serviceid')
                    for h in self.writer.get_matched_subscriptions()}
        return any(user_data_value(self.reader.get_matched_publication_data(h).qos, 'serviceid') in services - {None}
                   for h in self.reader.get_matched_publications())

    def wait_for_server(self, timeout: float = 30.0) -> None:
        end = time.monotonic() + timeout
        while not self.server_available():
            assert time.monotonic() < end, 'the service never became available'
            time.sleep(0.05)

    def call(self, timeout: float = 10.0, **body: Any) -> Any:
        self.seq += 1
        self.writer.write(self.request(guid=self.guid, seq=self.seq, **body))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for reply in self.reader.take(N=16):
                if reply.guid == self.guid and reply.seq == self.seq:  # rmw_take_response's filter
                    return reply
            time.sleep(0.01)
        raise AssertionError(f'no reply to request {self.seq} within {timeout} s')


@pytest.fixture(scope='module')
def graph(dds_env: dict[str, str]) -> Iterator[DomainParticipant]:
    domain = int(dds_env['ROS_DOMAIN_ID']) + 3
    env = {**dds_env, 'ROS_DOMAIN_ID': str(domain)}
    process = subprocess.Popen([sys.executable, '-m', 'shark_control.gait_node', '--ros-args', '-r', '__ns:=/'],
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    participant = DomainParticipant(domain)
    try:
        yield participant
    finally:
        process.send_signal(signal.SIGINT)
        try:
            _, stderr = process.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.communicate()
            raise
        assert process.returncode == 0, stderr


def parameter(name: str, value: float | str) -> Parameter:
    if isinstance(value, str):
        return Parameter(name=name, value=ParameterValue(type=STRING, string_value=value))
    return Parameter(name=name, value=ParameterValue(type=DOUBLE, double_value=value))


def test_ros2_param_list_get_set_over_rmw_cyclonedds_framing(graph: DomainParticipant) -> None:
    events = DataReader(graph, Topic(graph, 'rt/parameter_events', ParameterEvent), PARAMETERS_QOS)
    lister = RawClient(graph, '/gait_node/list_parameters', ListRequest, ListResponse)
    getter = RawClient(graph, '/gait_node/get_parameters', GetRequest, GetResponse)
    setter = RawClient(graph, '/gait_node/set_parameters', SetRequest, SetResponse)
    for client in (lister, getter, setter):
        client.wait_for_server()

    listed = lister.call(prefixes=[], depth=0).result
    assert {'robot_parameters', 'frequency', 'offset', 'pectoral_fin_angle', 'enable', 'use_sim_time'} <= set(
        listed.names)
    assert listed.prefixes == []

    (frequency, robot) = getter.call(names=['frequency', 'robot_parameters']).values
    assert (frequency.type, frequency.double_value) == (DOUBLE, 0.0)
    assert (robot.type, robot.string_value) == (STRING, '')
    assert getter.call(names=['frequency', 'no_such_parameter']).values == [], "rclpy's answer to an undeclared name"

    # Wait until the event reader sees the node's writer, so the accepted set's event is not missed.
    end = time.monotonic() + 10.0
    while not events.get_matched_publications():
        assert time.monotonic() < end, '/parameter_events never matched'
        time.sleep(0.05)
    (accepted,) = setter.call(parameters=[parameter('frequency', 0.5)]).results
    assert accepted.successful, accepted.reason
    range_refusal, callback_refusal = setter.call(
        parameters=[parameter('frequency', 5.0), parameter('robot_parameters', 'other.yaml')]).results
    assert not range_refusal.successful
    assert range_refusal.reason == 'Parameter frequency out of range Min: 0.0, Max: 1.2, value: 5.0'
    assert not callback_refusal.successful
    assert callback_refusal.reason == 'robot_parameters: read at start-up only'
    (now,) = getter.call(names=['frequency']).values
    assert now.double_value == 0.5, 'the refused set left the accepted value'

    changes: list[Parameter] = []
    end = time.monotonic() + 10.0
    while not changes and time.monotonic() < end:
        for event in events.take(N=100):
            assert event.node == '/gait_node'
            changes += event.changed_parameters
        time.sleep(0.02)
    assert [(p.name, p.value.double_value) for p in changes] == [('frequency', 0.5)], 'one event, the accepted set'
