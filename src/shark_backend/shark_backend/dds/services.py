"""ROS 2 services over Cyclone DDS, laid out as rmw_cyclonedds_cpp (Jazzy) lays them out.

A service ``/ns/name`` is two topics: requests on ``rq/ns/nameRequest`` (type
``pkg::srv::dds_::Name_Request_``) and replies on ``rr/ns/nameReply``
(``pkg::srv::dds_::Name_Response_``). Every request and reply is one CDR stream:
the encapsulation, a 16-byte header (``uint64`` client id, ``int64`` sequence
number, in the stream's byte order) and then the body; the server echoes the
header. The client id is the instance handle of the client's request writer, so
a client keeps the replies that carry it and drops the replies to other clients
of the same service, which share the reply topic.

Each client and service also names itself in the USER_DATA of its reader and
writer (``clientid=...;`` / ``serviceid=...;``, before ``typehash=...;``), which is
how rmw_cyclonedds pairs them: a client sees a server when a request reader and a
reply writer with the same service id are both matched; a server replies only once
its reply writer has matched the reader of the client that asked (it waits up to
100 ms for that, as rmw_cyclonedds does, then drops the reply).
"""

from __future__ import annotations

import itertools
import struct
import threading
import time
from collections.abc import Callable
from typing import Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.core import DDSException, InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from shark_backend.dds import messages
from shark_backend.dds.qos import QoSProfile
from shark_backend.errors import BackendError

HEADER_SIZE = 16
_ENCAPSULATION = 4
_REPLY_MATCH_WAIT_S = 0.1  # rmw_cyclonedds' rmw_send_response waits this long for the client's reader
_POLL_S = 0.01
_ANY_STATE = SampleState.Any | ViewState.Any | InstanceState.Any
# rmw_cyclonedds numbers the requests of all clients in a process from one counter.
_sequence_numbers = itertools.count(1)
_sequence_lock = threading.Lock()


class ServiceError(BackendError):
    """A malformed request or reply, or a failed write of one."""


def request_topic(service_name: str) -> str:
    """DDS topic of a service's requests: ``/ns/name`` -> ``rq/ns/nameRequest``."""
    return f'rq{service_name}Request'


def reply_topic(service_name: str) -> str:
    """DDS topic of a service's replies: ``/ns/name`` -> ``rr/ns/nameReply``."""
    return f'rr{service_name}Reply'


def _byte_order(cdr: bytes) -> str:
    # The encapsulation's second byte is 1 for little-endian CDR, 0 for big-endian.
    return '<' if cdr[1] & 1 else '>'


def frame(client_id: int, sequence: int, cdr: bytes) -> bytes:
    """The body's CDR with the request header between encapsulation and body.

    The header is 16 bytes, so the body keeps its 8-byte alignment and its bytes stay as
    they are serialized alone.
    """
    return cdr[:_ENCAPSULATION] + struct.pack(f'{_byte_order(cdr)}Qq', client_id, sequence) + cdr[_ENCAPSULATION:]


def unframe(data: bytes) -> tuple[int, int, bytes]:
    """(client id, sequence number, the body's CDR) of a framed request or reply."""
    if len(data) < _ENCAPSULATION + HEADER_SIZE:
        raise ServiceError(f'sample of {len(data)} bytes is shorter than the encapsulation and the '
                           f'{HEADER_SIZE}-byte request header')
    client_id, sequence = struct.unpack_from(f'{_byte_order(data)}Qq', data, _ENCAPSULATION)
    return client_id, sequence, data[:_ENCAPSULATION] + data[_ENCAPSULATION + HEADER_SIZE:]


def endpoint_id(participant_guid: bytes, counter: int) -> str:
    """A client or service id as rmw_cyclonedds writes it into USER_DATA.

    The participant's GUID prefix (12 bytes) then the big-endian counter, as hex bytes
    joined by dots; only the first is padded to two characters, with a space.
    """
    data = participant_guid[:12] + counter.to_bytes(4, 'big')
    return f'{data[0]:2x}' + ''.join(f'.{b:x}' for b in data[1:])


def endpoint_user_data(key: str, identifier: str, typename: str) -> bytes:
    """USER_DATA of a client's or service's reader or writer: its id, then the type hash."""
    return f'{key}={identifier};typehash={messages.type_hash(typename)};'.encode()


def user_data_value(qos: Qos | None, key: str) -> str | None:
    """The value of ``key`` in ``k=v;`` USER_DATA, or None if absent."""
    if qos is None or Policy.Userdata not in qos:
        return None
    for pair in qos[Policy.Userdata].data.decode(errors='replace').split(';'):
        name, sep, value = pair.partition('=')
        if sep and name == key:
            return value
    return None


class Future:
    """The outcome of a request, shaped like rclpy.task.Future (without an executor)."""

    def __init__(self) -> None:
        self._done = False
        self._cancelled = False
        self._result: Any = None
        self._exception: BaseException | None = None
        self._callbacks: list[Callable[[Future], None]] = []
        self._lock = threading.Lock()

    def done(self) -> bool:
        return self._done

    def cancelled(self) -> bool:
        return self._cancelled

    def result(self) -> Any:
        """The result, or None before it is done; raises the exception that was set instead."""
        if self._exception is not None:
            raise self._exception
        return self._result

    def exception(self) -> BaseException | None:
        return self._exception

    def set_result(self, result: Any) -> None:
        with self._lock:
            self._result = result
            self._done = True
        self._run_callbacks()

    def set_exception(self, exception: BaseException) -> None:
        with self._lock:
            self._exception = exception
            self._done = True
        self._run_callbacks()

    def cancel(self) -> None:
        with self._lock:
            if not self._done:
                self._cancelled = True
        self._run_callbacks()

    def add_done_callback(self, callback: Callable[[Future], None]) -> None:
        """Call ``callback(future)`` when done (now, if it is)."""
        with self._lock:
            if not self._done:
                self._callbacks.append(callback)
                return
        callback(self)

    def _run_callbacks(self) -> None:
        with self._lock:
            callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            callback(self)


def _endpoints(node: Any, srv_type: type, srv_name: str, qos: QoSProfile, *, is_service: bool) -> tuple[
        DataWriter, DataReader, str, str]:
    """The writer and reader of a service (replies out, requests in) or of a client (the reverse)."""
    typename = messages.typename_of(srv_type)
    request, response = f'{typename}_Request', f'{typename}_Response'
    context = node.context
    identifier = endpoint_id(context.gid, context.next_endpoint_id())
    key = 'serviceid' if is_service else 'clientid'
    participant = context.participant
    out_topic, out_type = (reply_topic(srv_name), response) if is_service else (request_topic(srv_name), request)
    in_topic, in_type = (request_topic(srv_name), request) if is_service else (reply_topic(srv_name), response)
    writer = DataWriter(participant, Topic(participant, out_topic, messages.framed_idl_struct(out_type)),
                        qos.dds_policies(endpoint_user_data(key, identifier, out_type)))
    reader = DataReader(participant, Topic(participant, in_topic, messages.framed_idl_struct(in_type)),
                        qos.dds_policies(endpoint_user_data(key, identifier, in_type)))
    # Build the (de)serializers now rather than inside the first request.
    for part, cls in ((request, srv_type.Request), (response, srv_type.Response)):  # type: ignore[attr-defined]
        messages.deserialize(messages.serialize(cls(), part), part)
    return writer, reader, request, response


def _take(reader: DataReader, depth: int, what: str) -> list[tuple[bytes, Any]]:
    got = ddspy_take(reader._ref, _ANY_STATE, max(depth, 16))
    if isinstance(got, int):
        raise ServiceError(f'take on {what} failed with DDS return code {got}')
    return [(data, info) for data, info in got if info.valid_data]


def _write(writer: DataWriter, data: bytes, what: str) -> None:
    ret = ddspy_write(writer._ref, messages.padded(data))
    if ret < 0:
        raise ServiceError(f'write on {what} failed with DDS return code {ret}')


class Service:
    """Answers requests with ``callback(request, response) -> response``, dispatched by spin."""

    def __init__(self, node: Any, srv_type: type, srv_name: str, callback: Callable[[Any, Any], Any],
                 qos: QoSProfile) -> None:
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.qos_profile = qos
        self.callback = callback
        self._logger = node.get_logger()
        self._writer, self._reader, self._request_type, self._response_type = _endpoints(
            node, srv_type, srv_name, qos, is_service=True)
        self.reader_gid = self._reader.guid.bytes
        self.writer_gid = self._writer.guid.bytes
        self.condition = ReadCondition(self._reader, _ANY_STATE)

    @property
    def service_name(self) -> str:
        return self.srv_name

    def dispatch(self) -> None:
        """Answer every request waiting; a request that cannot be read is logged and skipped."""
        for data, info in _take(self._reader, self.qos_profile.depth, request_topic(self.srv_name)):
            try:
                client_id, sequence, body = unframe(data)
                request = messages.deserialize(body, self._request_type)
            except (ServiceError, messages.MessageTypeError) as err:
                self._logger.warning(f'{self.srv_name}: request skipped: {err}')
                continue
            try:
                response = self.callback(request, self.srv_type.Response())  # type: ignore[attr-defined]
            except Exception as err:  # a request the callback chokes on must not end the node
                self._logger.error(f'{self.srv_name}: request {sequence} not answered: the callback raised {err!r}')
                continue
            self.send_response(response, (client_id, sequence, info.publication_handle))

    def send_response(self, response: Any, header: tuple[int, int, int]) -> None:
        """Reply to the request ``header`` (client id, sequence number, the request writer's handle)."""
        client_id, sequence, publication_handle = header
        deadline = time.monotonic() + _REPLY_MATCH_WAIT_S
        present = self._client_reader_matched(publication_handle)
        while present is False and time.monotonic() < deadline:
            time.sleep(_POLL_S)
            present = self._client_reader_matched(publication_handle)
        if present is None:
            return  # the client left: nobody to answer, as rmw_cyclonedds does
        if not present:
            self._logger.warning(f'{self.srv_name}: reply to request {sequence} dropped: the client\'s reply '
                                 f'reader did not match within {_REPLY_MATCH_WAIT_S * 1e3:.0f} ms')
            return
        try:
            cdr = messages.serialize(response, self._response_type)
        except messages.MessageTypeError as err:
            self._logger.error(f'{self.srv_name}: reply to request {sequence} dropped: {err}')
            return
        _write(self._writer, frame(client_id, sequence, cdr), reply_topic(self.srv_name))

    def _client_reader_matched(self, publication_handle: int) -> bool | None:
        """Whether the reply writer has matched the asking client's reply reader; None if the client is gone."""
        try:
            writer = self._reader.get_matched_publication_data(publication_handle)
        except DDSException:
            writer = None
        if writer is None:
            return None
        client = user_data_value(writer.qos, 'clientid')
        if client is None:
            return True  # a client that names no id: assume its reader is there (rmw_cyclonedds does)
        for handle in self._writer.get_matched_subscriptions():
            try:
                reader = self._writer.get_matched_subscription_data(handle)
            except DDSException:
                continue
            if reader is not None and user_data_value(reader.qos, 'clientid') == client:
                return True
        return False

    def destroy(self) -> None:
        for entity in (self.condition, self._reader, self._writer):
            entity.__del__()


class Client:
    """Sends requests to a service; replies complete the futures of call_async when spin dispatches them."""

    def __init__(self, node: Any, srv_type: type, srv_name: str, qos: QoSProfile) -> None:
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.qos_profile = qos
        self.context = node.context
        self._logger = node.get_logger()
        self._writer, self._reader, self._request_type, self._response_type = _endpoints(
            node, srv_type, srv_name, qos, is_service=False)
        self.reader_gid = self._reader.guid.bytes
        self.writer_gid = self._writer.guid.bytes
        # The header's client id, as rmw_cyclonedds takes it: the request writer's instance handle
        # (a uint64; cyclonedds-python hands it out as a signed int64).
        self._client_id = int(self._writer.get_instance_handle()) & 0xFFFF_FFFF_FFFF_FFFF
        self._pending: dict[int, Future] = {}
        self._lock = threading.Lock()
        self.condition = ReadCondition(self._reader, _ANY_STATE)

    @property
    def service_name(self) -> str:
        return self.srv_name

    def call_async(self, request: Any) -> Future:
        """Send ``request``; the future completes with the response."""
        if not isinstance(request, self.srv_type.Request):  # type: ignore[attr-defined]
            raise TypeError(f'{self.srv_name}: request must be a {messages.typename_of(self.srv_type)} Request, '
                            f'got {type(request).__name__}')
        data = messages.serialize(request, self._request_type)
        future = Future()
        with _sequence_lock:
            sequence = next(_sequence_numbers)
        with self._lock:
            self._pending[sequence] = future
        future.add_done_callback(self.remove_pending_request)
        _write(self._writer, frame(self._client_id, sequence, data), request_topic(self.srv_name))
        return future

    def remove_pending_request(self, future: Future) -> None:
        """Forget ``future``: a reply to it is then dropped."""
        with self._lock:
            for sequence, pending in self._pending.items():
                if pending is future:
                    del self._pending[sequence]
                    break

    def dispatch(self) -> None:
        """Complete the futures whose replies arrived; replies to other clients are dropped."""
        for data, _ in _take(self._reader, self.qos_profile.depth, reply_topic(self.srv_name)):
            try:
                client_id, sequence, body = unframe(data)
            except ServiceError as err:
                self._logger.warning(f'{self.srv_name}: reply skipped: {err}')
                continue
            if client_id != self._client_id:
                continue
            with self._lock:
                future = self._pending.get(sequence)
            if future is None:
                continue  # given up on, or answered twice
            try:
                future.set_result(messages.deserialize(body, self._response_type))
            except messages.MessageTypeError as err:
                future.set_exception(err)

    def service_is_ready(self) -> bool:
        """Whether a server is there, decided as rmw_service_server_is_available decides it.

        Servers that name a service id count once both their request reader and their
        reply writer are matched; without any service id, any matched pair will do.
        """
        readers = self._writer.get_matched_subscriptions()
        writers = self._reader.get_matched_publications()
        services = {user_data_value(self._matched(self._writer.get_matched_subscription_data, h), 'serviceid')
                    for h in readers} - {None}
        if not services:
            return bool(readers) and bool(writers)
        return any(user_data_value(self._matched(self._reader.get_matched_publication_data, h), 'serviceid')
                   in services for h in writers)

    @staticmethod
    def _matched(lookup: Callable[[int], Any], handle: int) -> Qos | None:
        try:
            endpoint = lookup(handle)
        except DDSException:
            return None
        return None if endpoint is None else endpoint.qos

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        """Wait until service_is_ready() (or the timeout, or shutdown); returns whether it is."""
        deadline = None if timeout_sec is None else time.monotonic() + timeout_sec
        while not self.context.shut_down and not self.service_is_ready():
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(_POLL_S)
        return self.service_is_ready()

    def destroy(self) -> None:
        for entity in (self.condition, self._reader, self._writer):
            entity.__del__()
