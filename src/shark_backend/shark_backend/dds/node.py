"""An rclpy-shaped Node over Cyclone DDS, with ROS 2 Jazzy's wire conventions.

One DomainParticipant per process (the context) carries every node, as in rmw
Jazzy. Topics are ``rt/<fully qualified name>`` with type ``pkg::msg::dds_::Name_``,
CDR by rosbags, USER_DATA ``typehash=RIHS01_...;`` on every reader and writer and
``enclave=/;`` on the participant; the node graph goes out on
``ros_discovery_info`` so ``ros2 node list`` shows the nodes; log lines go to
``/rosout``; ``use_sim_time`` makes clocks and timers follow ``/clock``. Services
follow rmw_cyclonedds (see services.py), and every node offers rclpy's parameter
services and publishes ``/parameter_events``.

One wait set holds the read conditions of every subscription, service and client;
a spin dispatches only the entities whose conditions it reports triggered, so idle
readers (a node's six parameter services) cost a spin nothing.
"""

from __future__ import annotations

import ctypes
import inspect
import itertools
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import InitVar, dataclass, field
from typing import Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import GuardCondition, InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from shark_backend.dds import messages
from shark_backend.dds.arguments import (
    RosArguments,
    normalize_namespace,
    parse_ros_arguments,
    resolve_topic,
    validate_node_name,
)
from shark_backend.dds.clock import Clock, Duration, Time
from shark_backend.dds.parameter_service import ParameterService
from shark_backend.dds.parameters import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    Parameter,
    ParameterAlreadyDeclaredException,
    ParameterDescriptor,
    ParameterNotDeclaredException,
    SetCallback,
    SetParametersResult,
    check_range,
    node_overrides,
)
from shark_backend.dds.qos import (
    DurabilityPolicy,
    QoSProfile,
    ReliabilityPolicy,
    SubscriptionEventCallbacks,
    as_profile,
    qos_profile_clock,
    qos_profile_discovery_info,
    qos_profile_parameter_events,
    qos_profile_rosout_default,
    qos_profile_services_default,
)
from shark_backend.dds.services import Client, Future, Service
from shark_backend.errors import BackendError
from shark_backend.interrupts import GATE
from shark_types import TypeHash

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
_MAX_WAIT_NS = 50_000_000  # bounded waits keep Ctrl-C prompt
_LEVELS = {'DEBUG': 10, 'INFO': 20, 'WARN': 30, 'ERROR': 40, 'FATAL': 50}
_PARAMETER_SEPARATOR = '.'
_DEPTH_RECURSIVE = 0  # rcl_interfaces/srv/ListParameters.Request.DEPTH_RECURSIVE


class ExternalShutdownException(BackendError):
    """The context was shut down while spinning."""


@dataclass(frozen=True)
class TopicEndpointInfo:
    """A discovered writer, shaped like rclpy's: its topic type, type hash and offered QoS.

    ``topic_type_hash`` is a TypeHash (version, 32 bytes), as rclpy's, built from the
    ``typehash=`` text of the writer's USER_DATA; printed, it reads ``RIHS01_<hex>``.
    """

    topic_type: str
    user_data_hash: InitVar[str]  # '' when the writer sent none: the hash is then unset, as rmw reports it
    qos_profile: QoSProfile
    topic_type_hash: TypeHash = field(init=False)

    def __post_init__(self, user_data_hash: str) -> None:
        object.__setattr__(self, 'topic_type_hash', TypeHash.parse(user_data_hash))


def _ros_type(dds_type: str) -> str | None:
    """``pkg::msg::dds_::Name_`` -> ``pkg/msg/Name``; None for non-ROS types."""
    parts = dds_type.split('::')
    if len(parts) != 4 or parts[2] != 'dds_' or not parts[3].endswith('_'):
        return None
    return f'{parts[0]}/{parts[1]}/{parts[3][:-1]}'


def _offered_profile(qos: Qos) -> QoSProfile:
    history = qos[Policy.History]
    return QoSProfile(
        depth=max(1, int(getattr(history, 'depth', 1) or 1)),
        reliability=ReliabilityPolicy.RELIABLE if isinstance(qos[Policy.Reliability], Policy.Reliability.Reliable)
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos[Policy.Durability] == Policy.Durability.TransientLocal
        else DurabilityPolicy.VOLATILE,
        lifespan=Duration(nanoseconds=int(getattr(qos[Policy.Lifespan], 'lifespan', 0) or 0)
                          if Policy.Lifespan in qos else 0))


class _WaitSet:
    """A cyclonedds WaitSet that also says which attached conditions triggered.

    cyclonedds-python's ``WaitSet.wait`` only counts them; ``dds_waitset_wait`` fills an
    array with the attach arguments of the triggered ones, which WaitSet sets to the
    address of a value it keeps per condition, so that address names the condition.
    """

    def __init__(self, participant: DomainParticipant) -> None:
        self._waitset = WaitSet(participant)
        self._dispatchers: dict[int, tuple[Node | None, Callable[[], None]]] = {}
        self._buffer = (ctypes.c_void_p * 1)()

    def attach(self, condition: Any, node: Node | None, dispatch: Callable[[], None]) -> None:
        """Watch ``condition``; when it triggers, spinning ``node`` calls ``dispatch``."""
        self._waitset.attach(condition)
        _, value = next(entry for entry in self._waitset.attached if entry[0] is condition)
        self._dispatchers[ctypes.addressof(value)] = (node, dispatch)
        self._buffer = (ctypes.c_void_p * len(self._waitset.attached))()

    def detach(self, condition: Any) -> None:
        for entity, value in self._waitset.attached:
            if entity is condition:
                self._dispatchers.pop(ctypes.addressof(value), None)
        self._waitset.detach(condition)

    def wait(self, timeout_ns: int) -> list[tuple[Node | None, Callable[[], None]]]:
        """Wait up to ``timeout_ns`` (0: just look) for conditions; the dispatchers of the triggered ones."""
        size = len(self._buffer)
        count = self._waitset._waitset_wait(self._waitset._ref, self._buffer, size, timeout_ns)
        if count < 0:
            raise BackendError(f'wait set wait failed with DDS return code {count}')
        return [self._dispatchers[address] for address in self._buffer[:min(count, size)]
                if address in self._dispatchers]


class _Context:
    """The process's participant, its node graph and its wait set."""

    def __init__(self, args: Sequence[str] | None, domain_id: int | None) -> None:
        self.arguments: RosArguments = parse_ros_arguments(list(sys.argv if args is None else args))
        domain = int(os.environ.get('ROS_DOMAIN_ID', '0')) if domain_id is None else domain_id
        self.participant = DomainParticipant(domain, qos=Qos(Policy.Userdata(b'enclave=/;')))
        self.gid = self.participant.guid.bytes
        self.waits = _WaitSet(self.participant)
        self.guard = GuardCondition(self.participant)
        self.waits.attach(self.guard, None, lambda: None)
        self._endpoint_ids = itertools.count(1)
        self.nodes: list[Node] = []
        self.lock = threading.RLock()
        self.shut_down = False
        info = 'rmw_dds_common/msg/ParticipantEntitiesInfo'
        self._graph_type = info
        self._graph_writer = _writer(self.participant, 'ros_discovery_info', info, qos_profile_discovery_info)
        self._publications = BuiltinDataReader(self.participant, BuiltinTopicDcpsPublication)
        self.writers: dict[bytes, tuple[str, TopicEndpointInfo]] = {}

    def next_endpoint_id(self) -> int:
        """The counter in the next client or service id (rmw_cyclonedds counts per context)."""
        with self.lock:
            return next(self._endpoint_ids)

    def discover(self) -> None:
        """Take what DDS discovery learned of writers since the last call."""
        for sample in self._publications.take(N=1000):
            key = sample.key.bytes
            if sample.sample_info.instance_state != InstanceState.Alive:
                self.writers.pop(key, None)
                continue
            typename = _ros_type(sample.type_name)
            if typename is None or not sample.topic_name.startswith('rt/'):
                continue
            user_data = sample.qos[Policy.Userdata].data if Policy.Userdata in sample.qos else b''
            text = user_data.decode(errors='replace')
            type_hash = text.split('typehash=', 1)[1].split(';', 1)[0] if 'typehash=' in text else ''
            self.writers[key] = (sample.topic_name[2:], TopicEndpointInfo(typename, type_hash,
                                                                         _offered_profile(sample.qos)))

    def publish_graph(self) -> None:
        """Republish the whole participant sample after any change, as rmw does."""
        info = messages.message_class(self._graph_type)()
        info.gid.data = self.gid
        entities = messages.message_class('rmw_dds_common/msg/NodeEntitiesInfo')
        gid = messages.message_class('rmw_dds_common/msg/Gid')
        with self.lock:
            for node in self.nodes:
                entry = entities(node_namespace=node.get_namespace(), node_name=node.get_name())
                # As rmw_dds_common: a service's request reader and a client's reply reader are the
                # node's readers (so `ros2 service list -n` and `ros2 param` find them), and the writers likewise.
                pairs: list[Service | Client] = [*node.services, *node.clients]
                entry.reader_gid_seq = [gid(data=g) for g in [*(s.gid for s in node.subscriptions),
                                                              *(e.reader_gid for e in pairs)]]
                entry.writer_gid_seq = [gid(data=g) for g in [*(p.gid for p in node.publishers),
                                                              *(e.writer_gid for e in pairs)]]
                info.node_entities_info_seq.append(entry)
        ddspy_write(self._graph_writer._ref, messages.padded(messages.serialize(info, self._graph_type)))

    def shutdown(self) -> None:
        with self.lock:
            if self.shut_down:
                return
            self.shut_down = True
            for node in list(self.nodes):
                node.destroy_node()
        self.guard.set(True)


_context: _Context | None = None


def _require_context() -> _Context:
    if _context is None or _context.shut_down:
        raise BackendError('init() has not been called, or the context was shut down')
    return _context


def init(*, args: Sequence[str] | None = None, domain_id: int | None = None) -> None:
    """Create the process's DDS participant; ``args`` default to sys.argv."""
    global _context  # noqa: PLW0603 - one context per process, as rclpy's default context
    if _context is not None and not _context.shut_down:
        raise BackendError('init() called twice without shutdown()')
    _context = _Context(args, domain_id)
    GATE.install()


def ok() -> bool:
    """Whether the context is initialized and not shut down."""
    return _context is not None and not _context.shut_down


def shutdown() -> None:
    """Shut the context down; raises if it was not running."""
    _require_context().shutdown()


def try_shutdown() -> None:
    """Shut the context down if it is running."""
    if ok():
        assert _context is not None
        _context.shutdown()


def remaining_args(args: Sequence[str] | None = None) -> list[str]:
    """The program's own arguments, with ``--ros-args ... --`` removed."""
    return parse_ros_arguments(list(sys.argv if args is None else args)).remaining


def _delete(entity: Any) -> None:
    """Delete a DDS entity now rather than at garbage collection (cyclonedds' own __del__ path)."""
    entity.__del__()


def _topic(participant: DomainParticipant, name: str, typename: str) -> Topic:
    return Topic(participant, name, messages.idl_struct(typename))


def _user_data(typename: str) -> bytes:
    return f'typehash={messages.type_hash(typename)};'.encode()


def _writer(participant: DomainParticipant, name: str, typename: str, qos: QoSProfile) -> DataWriter:
    return DataWriter(participant, _topic(participant, name, typename), qos.dds_policies(_user_data(typename)))


class Publisher:
    """Publishes one message type on one topic."""

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile) -> None:
        self.msg_type = msg_type
        self.topic_name = topic
        self.qos_profile = qos
        self._typename = messages.typename_of(msg_type)
        self._writer = _writer(node.context.participant, 'rt' + topic, self._typename, qos)
        self._ref = self._writer._ref  # the writer's entity handle, looked up once rather than per write
        self.gid = self._writer.guid.bytes
        # rosbags builds a type's serializer on first use: build it now, not inside the first publish.
        messages.serialize(msg_type(), self._typename)

    def publish(self, msg: object) -> None:
        """Serialize and write ``msg``; CDR bytes (as rclpy accepts) go out as they are, zero-padded to a word."""
        # Serialized payloads (a simulator's hundreds a sim second) go straight to the writer: Cyclone
        # copies any contiguous buffer into its own sample; only one that ends mid-word is copied, to pad it.
        if type(msg) is bytes:
            payload = msg
        elif isinstance(msg, (bytearray, memoryview)):
            payload = bytes(msg)
        else:
            payload = messages.serialize(msg, self._typename)
        ret = ddspy_write(self._ref, messages.padded(payload))
        if ret < 0:
            raise BackendError(f'write on {self.topic_name} failed with DDS return code {ret}')

    def get_subscription_count(self) -> int:
        """Matched readers."""
        return len(self._writer.get_matched_subscriptions())

    def destroy(self) -> None:
        _delete(self._writer)


class Subscription:
    """Calls ``callback(msg)`` for each sample taken on one topic."""

    def __init__(self, node: Node, msg_type: type, topic: str, callback: Callable[[Any], None],
                 qos: QoSProfile, raw: bool = False) -> None:  # callback(msg) or callback(msg, info)
        self.msg_type = msg_type
        self.topic_name = topic
        self.qos_profile = qos
        self.callback = callback
        self.raw = raw
        self._typename = messages.typename_of(msg_type)
        participant = node.context.participant
        self._reader = DataReader(participant, _topic(participant, 'rt' + topic, self._typename),
                                  qos.dds_policies(_user_data(self._typename)))
        self.gid = self._reader.guid.bytes
        self._ref = self._reader._ref
        # All the reader's history can hold in one take: a smaller batch caps a fast topic's rate.
        self._batch = max(qos.depth, 256)
        self.condition = ReadCondition(self._reader, _ANY)
        self._decode = messages.deserializer(self._typename)
        if not raw:  # and its deserializer, not inside the first callback
            self._decode(messages.serialize(msg_type(), self._typename))
        # rclpy passes the message info (timestamps) to callbacks that take a second argument.
        self.with_info = len(inspect.signature(callback).parameters) >= 2

    def _take_raw(self, limit: int | None = None) -> list[Any]:
        got = ddspy_take(self._ref, _ANY, self._batch if limit is None else limit)
        if isinstance(got, int):
            raise BackendError(f'take on {self.topic_name} failed with DDS return code {got}')
        return got

    def take(self, limit: int | None = None) -> list[tuple[bytes, dict[str, int]]]:
        """Raw samples waiting (at most ``limit``, else a batch): CDR bytes and rclpy's message info (source and
        receive time, ns)."""
        got = self._take_raw(limit)
        received = time.time_ns()
        return [(data, {'source_timestamp': info.source_timestamp, 'received_timestamp': received})
                for data, info in got if info.valid_data]

    def dispatch(self) -> None:
        """Call back with each sample waiting; the message info only for a callback that takes it."""
        if self.with_info:
            for data, info in self.take():
                self.callback(data if self.raw else self._decode(data), info)  # type: ignore[call-arg]
            return
        callback, decode = self.callback, self._decode
        for data, info in self._take_raw():
            if info.valid_data:
                callback(data if self.raw else decode(data))

    def get_publisher_count(self) -> int:
        """Matched writers."""
        return len(self._reader.get_matched_publications())

    def deserialize(self, data: bytes) -> object:
        return self._decode(data)

    def destroy(self) -> None:
        _delete(self.condition)
        _delete(self._reader)


class Timer:
    """Calls ``callback()`` every ``period`` ns of its clock (every spin when 0), on rcl's schedule.

    As rcl_timer_call does: the schedule is fixed when the timer is made (first call one
    period after creation), each call moves the next one on by exactly one period, and a
    timer that fell several periods behind skips the missed calls but keeps its phase. So
    on sim time, where the clock reads 0 until /clock runs, a timer made before the clock
    starts calls at period, 2 period, ... of sim time, however late its process saw each
    /clock sample. A clock that went back before the last call (sim time switched on, a
    replay restarted) starts the schedule again one period from then, as rcl's time-jump
    handler does.
    """

    def __init__(self, period_ns: int, callback: Callable[[], None], clock: Clock) -> None:
        self.timer_period_ns = period_ns
        self.callback = callback
        self._clock = clock
        self.cancelled = False
        self._last = self._now()
        self._next = self._last + period_ns

    def _now(self) -> int:
        return self._clock.now_ns() if self._clock.ros_time_is_active else time.monotonic_ns()

    def _follow_jumps(self, now: int) -> None:
        if now < self._last:
            self._last = now
            self._next = now + self.timer_period_ns

    def due_in(self) -> int | None:
        """ns until the next call (<= 0: due), or None while cancelled."""
        if self.cancelled:
            return None
        now = self._now()
        self._follow_jumps(now)
        return self._next - now

    def fire(self) -> None:
        """Call back, and schedule the next call on the period grid after now."""
        now = self._now()
        self._follow_jumps(now)
        self._last = now
        period = self.timer_period_ns
        self._next += period
        if self._next < now:
            # Behind by one period or more: the first grid point not before now (for period 0: now).
            self._next = now if period == 0 else self._next + -(-(now - self._next) // period) * period
        self.callback()

    def cancel(self) -> None:
        self.cancelled = True

    def reset(self) -> None:
        """Run again (after cancel), on a new schedule: first call a full period from now."""
        self.cancelled = False
        self._last = self._now()
        self._next = self._last + self.timer_period_ns

    def is_canceled(self) -> bool:
        return self.cancelled


class Logger:
    """rcutils-style console lines plus rcl_interfaces/msg/Log on /rosout."""

    def __init__(self, node: Node, name: str, level: str) -> None:
        self._node = node
        self.name = name
        self._level = _LEVELS.get(level, 20)
        self._log_type = messages.message_class('rcl_interfaces/msg/Log')
        self._publisher: Publisher | None = None

    def _emit(self, level: str, text: str) -> None:
        severity = _LEVELS[level]
        if severity < self._level:
            return
        stamp = self._node.get_clock().now()
        sec, nsec = stamp.seconds_nanoseconds()
        print(f'[{level}] [{sec}.{nsec:09d}] [{self.name}]: {text}', file=sys.stderr, flush=True)
        if self._publisher is None:
            self._publisher = Publisher(self._node, self._log_type, '/rosout', qos_profile_rosout_default)
            self._node.context.publish_graph()
        frame = sys._getframe(2)
        self._publisher.publish(self._log_type(stamp=stamp.to_msg(), level=severity, name=self.name, msg=text,
                                               file=frame.f_code.co_filename, function=frame.f_code.co_name,
                                               line=frame.f_lineno))

    def debug(self, text: str) -> None:
        self._emit('DEBUG', text)

    def info(self, text: str) -> None:
        self._emit('INFO', text)

    def warning(self, text: str) -> None:
        self._emit('WARN', text)

    warn = warning

    def error(self, text: str) -> None:
        self._emit('ERROR', text)

    def fatal(self, text: str) -> None:
        self._emit('FATAL', text)

    def destroy(self) -> None:
        if self._publisher is not None:
            self._publisher.destroy()


class Node:
    """A ROS 2 node: parameters, publishers, subscriptions, services, clients, timers, clock, logger."""

    def __init__(self, node_name: str, *, namespace: str | None = None,
                 cli_args: Sequence[str] | None = None,
                 start_parameter_services: bool = True,
                 parameter_overrides: Sequence[Parameter] | None = None) -> None:
        self.context = _require_context()
        arguments = self.context.arguments
        if cli_args is not None:
            arguments = parse_ros_arguments(['node', '--ros-args', *cli_args])
        self._name = arguments.node_name or node_name
        validate_node_name(self._name)
        self._namespace = normalize_namespace(arguments.namespace or namespace or '/')
        self._remaps = arguments.remaps
        self.publishers: list[Publisher] = []
        self.subscriptions: list[Subscription] = []
        self.services: list[Service] = []
        self.clients: list[Client] = []
        self.timers: list[Timer] = []
        self._clock = Clock()
        self._parameters: dict[str, Parameter] = {}
        self._descriptors: dict[str, Any] = {}
        self._set_callbacks: list[SetCallback] = []
        self._overrides = node_overrides(arguments.parameter_sources, self.get_fully_qualified_name())
        for parameter in parameter_overrides or ():
            self._overrides[parameter.name] = parameter.value
        self._logger = Logger(self, self.get_fully_qualified_name().lstrip('/').replace('/', '.'),
                              arguments.log_level or 'INFO')
        self._clock_subscription: Subscription | None = None
        with self.context.lock:
            self.context.nodes.append(self)
        # Before the first declaration, which announces itself on it (as rclpy orders it).
        self._parameter_events = self.create_publisher(
            messages.message_class('rcl_interfaces/msg/ParameterEvent'), '/parameter_events',
            qos_profile_parameter_events)
        self.declare_parameter('use_sim_time', False)
        self._apply_sim_time(bool(self.get_parameter('use_sim_time').value))
        self.add_on_set_parameters_callback(self._on_sim_time)
        if start_parameter_services:
            ParameterService(self)
        self.context.publish_graph()

    # names
    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        return f'{self._namespace.rstrip("/")}/{self._name}'

    def resolve_topic_name(self, topic: str) -> str:
        return resolve_topic(topic, self._namespace, self._name, self._remaps)

    def resolve_service_name(self, service: str) -> str:
        """Service names expand and remap as topic names do."""
        return resolve_topic(service, self._namespace, self._name, self._remaps)

    # time and logging
    def get_clock(self) -> Clock:
        return self._clock

    def get_logger(self) -> Logger:
        return self._logger

    def _apply_sim_time(self, active: bool) -> None:
        self._clock.set_sim_time(active)
        if active and self._clock_subscription is None:
            clock_type = messages.message_class('rosgraph_msgs/msg/Clock')
            self._clock_subscription = self.create_subscription(
                clock_type, '/clock', self._on_clock, qos_profile_clock)

    def _on_clock(self, msg: Any) -> None:
        self._clock.set_sim_now(Time.from_msg(msg.clock).nanoseconds)

    def _on_sim_time(self, params: list[Parameter]) -> Any:
        for param in params:
            if param.name == 'use_sim_time':
                self._apply_sim_time(bool(param.value))
        return SetParametersResult(successful=True)

    # entities
    def create_publisher(self, msg_type: type, topic: str, qos_profile: QoSProfile | int) -> Publisher:
        publisher = Publisher(self, msg_type, self.resolve_topic_name(topic), as_profile(qos_profile))
        self.publishers.append(publisher)
        self.context.publish_graph()
        return publisher

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: QoSProfile | int, *, event_callbacks: SubscriptionEventCallbacks | None = None,
                            raw: bool = False) -> Subscription:
        """Call ``callback`` with each message on ``topic`` (``raw``: its CDR bytes); no QoS events are raised."""
        subscription = Subscription(self, msg_type, self.resolve_topic_name(topic), callback,
                                    as_profile(qos_profile), raw)
        self.subscriptions.append(subscription)
        self.context.waits.attach(subscription.condition, self, subscription.dispatch)
        self.context.publish_graph()
        return subscription

    def create_service(self, srv_type: type, srv_name: str, callback: Callable[[Any, Any], Any], *,
                       qos_profile: QoSProfile = qos_profile_services_default,
                       callback_group: object = None) -> Service:
        """Answer ``srv_name`` with ``callback(request, response) -> response``.

        ``callback_group`` is accepted as rclpy takes it; every callback runs in the spinning
        thread, one at a time, as in rclpy's default (mutually exclusive) group.
        """
        service = Service(self, srv_type, self.resolve_service_name(srv_name), callback, qos_profile)
        self.services.append(service)
        self.context.waits.attach(service.condition, self, service.dispatch)
        self.context.publish_graph()
        return service

    def create_client(self, srv_type: type, srv_name: str, *,
                      qos_profile: QoSProfile = qos_profile_services_default,
                      callback_group: object = None) -> Client:
        """A client of ``srv_name``; its replies arrive while the node spins (``callback_group`` as above)."""
        client = Client(self, srv_type, self.resolve_service_name(srv_name), qos_profile)
        self.clients.append(client)
        self.context.waits.attach(client.condition, self, client.dispatch)
        self.context.publish_graph()
        return client

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None]) -> Timer:
        timer = Timer(round(timer_period_sec * 1e9), callback, self._clock)
        self.timers.append(timer)
        return timer

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        """Every topic some writer offers, with its types (rclpy's order: by name)."""
        self.context.discover()
        found: dict[str, set[str]] = {}
        for topic, info in self.context.writers.values():
            found.setdefault(topic, set()).add(info.topic_type)
        return [(topic, sorted(types)) for topic, types in sorted(found.items())]

    def get_publishers_info_by_topic(self, topic_name: str) -> list[TopicEndpointInfo]:
        """The writers of ``topic_name``, with their offered QoS and type hash."""
        self.context.discover()
        name = self.resolve_topic_name(topic_name)
        return [info for topic, info in self.context.writers.values() if topic == name]

    def destroy_timer(self, timer: Timer) -> None:
        timer.cancel()
        self.timers.remove(timer)

    def destroy_publisher(self, publisher: Publisher) -> bool:
        """Delete one publisher (its writer, and with it any history kept for late joiners)."""
        if publisher not in self.publishers:
            return False
        self.publishers.remove(publisher)
        publisher.destroy()
        self.context.publish_graph()
        return True

    def destroy_node(self) -> None:
        """Delete the node's readers and writers and drop it from the graph."""
        entities: list[Subscription | Service | Client] = [*self.subscriptions, *self.services, *self.clients]
        for entity in entities:
            self.context.waits.detach(entity.condition)
            entity.destroy()
        for publisher in self.publishers:
            publisher.destroy()
        self._logger.destroy()
        self.subscriptions.clear()
        self.services.clear()
        self.clients.clear()
        self.publishers.clear()
        self.timers.clear()
        with self.context.lock:
            if self in self.context.nodes:
                self.context.nodes.remove(self)
        if not self.context.shut_down:
            self.context.publish_graph()

    # parameters, with rclpy's semantics and its words for every refusal
    def declare_parameter(self, name: str, value: object = None, descriptor: Any = None,
                          ignore_override: bool = False) -> Parameter:
        """Declare ``name`` with a default and an optional descriptor; an override wins over the default.

        The default's type is the parameter's type unless the descriptor asks for dynamic typing.
        """
        if name in self._parameters:
            raise ParameterAlreadyDeclaredException([name])
        if descriptor is None:
            descriptor = ParameterDescriptor(dynamic_typing=value is None)
        if not descriptor.dynamic_typing:
            descriptor.type = int(Parameter.Type.from_parameter_value(value))
            if descriptor.type == Parameter.Type.NOT_SET:
                raise ValueError(f'{name}: cannot declare a statically typed parameter with default value '
                                 'of type PARAMETER_NOT_SET')
        chosen = value if ignore_override or name not in self._overrides else self._overrides[name]
        parameter = Parameter(name, value=chosen)
        result = self._set_parameters_atomically_common([parameter], {name: descriptor}, allow_not_set_type=True)
        if not result.successful:
            if result.reason.startswith('Wrong parameter type'):
                raise InvalidParameterTypeException(parameter, Parameter.Type(descriptor.type).name)
            raise InvalidParameterValueException(name, chosen, result.reason)
        return self._parameters[name]

    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def get_parameter(self, name: str) -> Parameter:
        try:
            return self._parameters[name]
        except KeyError:
            raise ParameterNotDeclaredException(name) from None

    def get_parameters(self, names: Sequence[str]) -> list[Parameter]:
        return [self.get_parameter(name) for name in names]

    def get_parameter_type(self, name: str) -> int:
        """The ParameterType number of a declared parameter."""
        return int(self.get_parameter(name).type_)

    def get_parameter_types(self, names: Sequence[str]) -> list[int]:
        return [self.get_parameter_type(name) for name in names]

    def describe_parameter(self, name: str) -> Any:
        try:
            return self._descriptors[name]
        except KeyError:
            raise ParameterNotDeclaredException(name) from None

    def describe_parameters(self, names: Sequence[str]) -> list[Any]:
        return [self.describe_parameter(name) for name in names]

    def list_parameters(self, prefixes: Sequence[str], depth: int) -> Any:
        """rcl_interfaces/msg/ListParametersResult: the names under ``prefixes`` down to ``depth`` (0: all)."""
        if depth < 0:
            raise ValueError(f'depth: must be >= 0, got {depth}')
        result = messages.message_class('rcl_interfaces/msg/ListParametersResult')()

        def shallow(name: str) -> bool:
            return name.count(_PARAMETER_SEPARATOR) < depth

        everything = not prefixes and depth == _DEPTH_RECURSIVE
        for name in self._parameters:
            if not everything and not (not prefixes and shallow(name)) and not any(
                    name == prefix or (name.startswith(prefix + _PARAMETER_SEPARATOR)
                                       and (depth == _DEPTH_RECURSIVE or shallow(name[len(prefix) + 1:])))
                    for prefix in prefixes):
                continue
            result.names.append(name)
            if _PARAMETER_SEPARATOR in name:
                prefix = name.rsplit(_PARAMETER_SEPARATOR, 1)[0]
                if prefix not in result.prefixes:
                    result.prefixes.append(prefix)
        return result

    def add_on_set_parameters_callback(self, callback: SetCallback) -> None:
        """``callback(params) -> SetParametersResult`` runs before any set (and declare), newest first."""
        self._set_callbacks.insert(0, callback)

    def set_parameters(self, parameter_list: Sequence[Parameter]) -> list[Any]:
        """Set each parameter on its own; one SetParametersResult per parameter.

        Raises ParameterNotDeclaredException for a parameter never declared, as rclpy does.
        """
        return [self._set_parameters_atomically([param]) for param in parameter_list]

    def set_parameters_atomically(self, parameter_list: Sequence[Parameter]) -> Any:
        """Set all of them or none; one SetParametersResult."""
        return self._set_parameters_atomically(list(parameter_list))

    def _set_parameters_atomically(self, parameter_list: list[Parameter]) -> Any:
        undeclared = [param.name for param in parameter_list if param.name not in self._parameters]
        if undeclared:
            # rclpy Jazzy names the undeclared parameters after the first one (any() has consumed the
            # first from its generator): keep its words, which are what a ROS 2 caller sees.
            raise ParameterNotDeclaredException(undeclared[1:])
        return self._set_parameters_atomically_common(parameter_list)

    def _apply_descriptor(self, parameter: Parameter, descriptor: Any, check_read_only: bool) -> Any:
        descriptor.name = parameter.name
        if check_read_only and descriptor.read_only:
            return SetParametersResult(successful=False,
                                       reason=f'Trying to set a read-only parameter: {parameter.name}.')
        if descriptor.dynamic_typing:
            descriptor.type = int(parameter.type_)
        elif parameter.name in self._parameters and parameter.type_ is Parameter.Type.NOT_SET:
            return SetParametersResult(successful=False, reason='Static parameter cannot be undeclared')
        elif parameter.type_ is not Parameter.Type.NOT_SET and int(parameter.type_) != descriptor.type:
            return SetParametersResult(successful=False, reason=(
                f"Wrong parameter type, expected '{Parameter.Type(descriptor.type)!s}' got '{parameter.type_!s}'"))
        reason = check_range(parameter.name, parameter.value, descriptor)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _set_parameters_atomically_common(self, parameter_list: list[Parameter],
                                          descriptors: dict[str, Any] | None = None,
                                          allow_not_set_type: bool = False) -> Any:
        """Check descriptors (read-only unless declaring), then the set callbacks; then store and announce."""
        for param in parameter_list:
            descriptor = (descriptors or self._descriptors).get(param.name)
            if descriptor is not None:
                result = self._apply_descriptor(param, descriptor, check_read_only=descriptors is None)
                if not result.successful:
                    return result
        for callback in self._set_callbacks:
            result = callback(parameter_list)
            if not result.successful:
                return result
        event = messages.message_class('rcl_interfaces/msg/ParameterEvent')(node=self.get_fully_qualified_name())
        for param in parameter_list:
            if not allow_not_set_type and param.type_ is Parameter.Type.NOT_SET:
                event.deleted_parameters.append(param.to_parameter_msg())
                self._parameters.pop(param.name, None)
                self._descriptors.pop(param.name, None)
                continue
            if descriptors is not None:
                self._descriptors[param.name] = descriptors[param.name]
            elif param.name not in self._descriptors:
                self._descriptors[param.name] = ParameterDescriptor(name=param.name, dynamic_typing=True)
            previous = self._parameters.get(param.name)
            if previous is None or previous.type_ is Parameter.Type.NOT_SET:
                event.new_parameters.append(param.to_parameter_msg())
            else:
                event.changed_parameters.append(param.to_parameter_msg())
            self._parameters[param.name] = param
        event.stamp = self._clock.now().to_msg()
        self._parameter_events.publish(event)
        return SetParametersResult(successful=True)


def _spin_nodes_once(nodes: Sequence[Node], timeout_sec: float | None) -> None:
    """One wait for the nodes' work (bounded), then what is ready: their samples, requests and replies, then
    their due timers, node by node in the order given."""
    context = _context
    if context is None or context.shut_down:
        raise ExternalShutdownException('context shut down')
    waits = [t.due_in() for node in nodes for t in node.timers]
    pending = [w for w in waits if w is not None]
    limit = _MAX_WAIT_NS if timeout_sec is None else min(_MAX_WAIT_NS, int(timeout_sec * 1e9))
    wait_ns = max(0, min([limit, *pending]))
    ready = context.waits.wait(wait_ns)
    for owner, dispatch in ready:
        if owner in nodes:  # nodes compare by identity
            dispatch()
    for node in nodes:
        for timer in list(node.timers):
            due = timer.due_in()
            if due is not None and due <= 0:
                timer.fire()
    if context.shut_down:
        raise ExternalShutdownException('context shut down')


class SingleThreadedExecutor:
    """rclpy's SingleThreadedExecutor: the nodes added share one wait, and their callbacks run in turn.

    Several nodes in one process (sim_node and its controllers) exchange their messages
    through the process's one participant, with no other process to wake on each of them.
    """

    def __init__(self, *, context: Any = None) -> None:
        self._nodes: tuple[Node, ...] = ()  # rebuilt on add and remove, not in every spin

    def add_node(self, node: Node) -> bool:
        """Spin ``node`` too; False if it was already added."""
        if node in self._nodes:  # nodes compare by identity
            return False
        self._nodes = (*self._nodes, node)
        return True

    def remove_node(self, node: Node) -> None:
        self._nodes = tuple(n for n in self._nodes if n is not node)

    def get_nodes(self) -> list[Node]:
        return list(self._nodes)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait for work (bounded) and do what is ready, for every node added."""
        with GATE.callbacks():
            _spin_nodes_once(self._nodes, timeout_sec)

    def spin(self) -> None:
        """Process the nodes' work until interrupted, asked to stop, or the context shuts down."""
        GATE.spin(lambda: _spin_nodes_once(self._nodes, None))

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """Stop spinning the nodes (they stay alive, as in rclpy)."""
        self._nodes = ()
        return True


def spin_once(node: Node, *, executor: SingleThreadedExecutor | None = None, timeout_sec: float | None = None) -> None:
    """Wait for work (bounded) and do what is ready: samples, requests and replies, then due timers."""
    if executor is not None:
        executor.add_node(node)  # for this call only, as rclpy.spin_once does
        try:
            executor.spin_once(timeout_sec)
        finally:
            executor.remove_node(node)
        return
    with GATE.callbacks():
        _spin_nodes_once((node,), timeout_sec)


def spin(node: Node, executor: SingleThreadedExecutor | None = None) -> None:
    """Process the node's work (and that of the executor's other nodes) until interrupted, asked to stop, or
    the context shuts down."""
    if executor is None:
        GATE.spin(lambda: _spin_nodes_once((node,), None))
        return
    executor.add_node(node)
    try:
        executor.spin()
    finally:
        executor.remove_node(node)


def spin_until_future_complete(node: Node, future: Future, *, timeout_sec: float | None = None) -> None:
    """Spin ``node`` until ``future`` is done, the context shuts down, or ``timeout_sec`` passes (None or < 0:
    no limit)."""
    deadline = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
    while ok() and not future.done():
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            return
        spin_once(node, timeout_sec=left)
