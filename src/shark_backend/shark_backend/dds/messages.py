"""ROS 2 message and service types for the DDS backend.

Definitions come from rosbags' Jazzy typestore (the common interfaces) plus the
project's own ``shark_interfaces/msg/*.msg``, the files rosidl builds on Jazzy,
registered once in ``shark_types``, and the services the backend offers
(``dds/srv/<pkg>/<Name>.srv``: rosbags' store has no services), registered into the
same store. For each type this module provides:

- a message class shaped like rosidl's Python classes: constructible with
  defaults, fields assigned as attributes, numeric arrays as numpy arrays;
- CDR (XCDR1, little endian) through :mod:`shark_backend.dds.cdr`'s generated codecs,
  which read the attributes of any object, so these classes serialize as they are,
  and decode into rosbags' classes;
- the RIHS01 type hash, with rosidl's rule that ``char`` hashes as ``uint8``
  (rosbags 0.11.9 hashes it as ``char``), from ``shark_types``;
- the DDS type name ``pkg::msg::dds_::Name_`` and a cyclonedds IdlStruct with the
  same layout, which Cyclone needs to create a typed topic.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, cast

import numpy as np
from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.idl import types as idl
from rosbags.typesys import get_types_from_msg

from shark_backend.dds import cdr
from shark_backend.errors import BackendError

# The one typestore and hash rule, shared with rclpy processes and the bag tools; re-exported for the backend.
from shark_types import type_hash as shared_type_hash
from shark_types import typestore as typestore  # noqa: PLC0414

_BASE_DTYPES: dict[str, type[np.generic]] = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8, 'uint8': np.uint8,
    'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
    'int64': np.int64, 'uint64': np.uint64, 'float32': np.float32, 'float64': np.float64,
}
_BASE_IDL: dict[str, object] = {
    'bool': bool, 'byte': idl.byte, 'char': idl.uint8, 'int8': idl.int8, 'uint8': idl.uint8,
    'int16': idl.int16, 'uint16': idl.uint16, 'int32': idl.int32, 'uint32': idl.uint32,
    'int64': idl.int64, 'uint64': idl.uint64, 'float32': idl.float32, 'float64': idl.float64,
    'string': str,
}
_NODE_BASE, _NODE_NAME, _NODE_ARRAY, _NODE_SEQUENCE = 1, 2, 3, 4
_LOCK = threading.RLock()  # idl_struct recurses into nested types


class MessageTypeError(BackendError):
    """A message type is unknown or a message does not fit its type."""


def _fields(typename: str) -> list[tuple[str, tuple[int, Any]]]:
    _register_services(typename)
    try:
        return list(typestore().fielddefs[typename][1])
    except KeyError:
        raise MessageTypeError(f'unknown message type {typename!r}') from None


def dds_type_name(typename: str) -> str:
    """``sensor_msgs/msg/Imu`` -> ``sensor_msgs::msg::dds_::Imu_``."""
    package, kind, name = typename.split('/')
    return f'{package}::{kind}::dds_::{name}_'


@cache
def type_hash(typename: str) -> str:
    """RIHS01 hash of ``typename`` (a message, or a service: ``pkg/srv/Name``) as rosidl computes it on Jazzy."""
    _register_services(typename)  # a service's types enter the shared store on first use
    return shared_type_hash(typename)


def _default(node: tuple[int, Any]) -> Callable[[], object]:
    kind, detail = node
    if kind == _NODE_BASE:
        base = detail[0]
        if base == 'string':
            return str
        if base == 'bool':
            return bool
        if base.startswith('float'):
            return float
        return int
    if kind == _NODE_NAME:
        return message_class(detail)
    inner, size = detail
    if inner[0] == _NODE_BASE and inner[1][0] in _BASE_DTYPES:
        dtype = _BASE_DTYPES[inner[1][0]]
        length = size if kind == _NODE_ARRAY else 0
        return lambda: np.zeros(length, dtype=dtype)
    if kind == _NODE_ARRAY:
        element = _default(inner)
        return lambda: [element() for _ in range(size)]
    return list


class Message:
    """Base of the generated message classes."""

    __slots__ = ()
    _typename: str = ''
    _defaults: tuple[tuple[str, Callable[[], object]], ...] = ()

    def __init__(self, **fields: object) -> None:
        for name, make in self._defaults:
            setattr(self, name, fields.pop(name) if name in fields else make())
        if fields:
            raise TypeError(f'{self._typename} has no fields {sorted(fields)}')

    def __repr__(self) -> str:
        inner = ', '.join(f'{name}={getattr(self, name)!r}' for name, _ in self._defaults)
        return f'{self._typename.replace("/msg/", ".msg.")}({inner})'

    def __eq__(self, other: object) -> bool:
        if not hasattr(other, '__slots__') and not hasattr(other, '__dataclass_fields__'):
            return NotImplemented
        for name, _ in self._defaults:
            mine, theirs = getattr(self, name), getattr(other, name, None)
            if isinstance(mine, np.ndarray) or isinstance(theirs, np.ndarray):
                if not np.array_equal(np.asarray(mine), np.asarray(theirs)):
                    return False
            elif mine != theirs:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]  # mutable, like rosidl's classes


@cache
def message_class(typename: str) -> Any:
    """The rosidl-shaped class of ``typename`` (``pkg/msg/Name``); typed Any, as its fields are dynamic.

    For a service (``pkg/srv/Name``) the class holds ``Request``, ``Response`` and ``Event``, as rosidl's.
    """
    package, kind, name = typename.split('/')
    if kind == 'srv' and not name.endswith(_SERVICE_PARTS):
        return _service_class(typename)
    fields = _fields(typename)
    namespace = {
        '__slots__': tuple(name for name, _ in fields),
        '_typename': typename,
        '_defaults': tuple((name, _default(node)) for name, node in fields),
        '__module__': f'{package}.{kind}',
    }
    return type(typename.rsplit('/', maxsplit=1)[-1], (Message,), namespace)


class ServiceType:
    """Base of the generated service classes: ``Request``, ``Response`` and ``Event`` message classes."""

    _typename: str = ''
    Request: Any
    Response: Any
    Event: Any


def _service_class(typename: str) -> Any:
    package, _, name = typename.split('/')
    namespace = {'_typename': typename, '__module__': f'{package}.srv',
                 **{part: message_class(f'{typename}_{part}') for part in ('Request', 'Response', 'Event')}}
    return type(name, (ServiceType,), namespace)


def typename_of(message_type: type) -> str:
    """``pkg/msg/Name`` (or ``pkg/srv/Name``) of a generated class."""
    typename = getattr(message_type, '_typename', '')
    if not typename:
        raise MessageTypeError(f'{message_type!r} is not a message class of this backend')
    return str(typename)


@cache
def _codec(typename: str) -> cdr.Codec:
    _fields(typename)  # a known type, its service's parts registered
    return cdr.codec(typename)


def serialize(message: object, typename: str) -> bytes:
    """CDR bytes with the XCDR1 little-endian header ``00 01 00 00``; numeric arrays may be lists or bytes, as
    rosidl accepts them."""
    encode = _codec(typename).encode
    try:
        return encode(message)
    except (AttributeError, TypeError, ValueError, KeyError, struct.error) as err:
        raise MessageTypeError(f'cannot serialize a {typename}: {err}') from err


def padded(payload: bytes) -> bytes:
    """``payload`` with zeros to a whole number of 4-byte words, as rmw_cyclonedds (Jazzy) sends every sample.

    Cyclone sends samples in whole words; a payload that ends mid-word goes out with what memory
    holds after its end, which made the same message's bytes differ from run to run. The header's
    options stay 0, as rmw_cyclonedds leaves them, and CDR readers ignore the trailing zeros.
    """
    pad = -len(payload) % 4
    return payload + bytes(pad) if pad else payload


def deserialize(data: bytes | memoryview, typename: str) -> object:
    """A message from CDR bytes (rosbags' dataclass: same fields as the generated class)."""
    return deserializer(typename)(bytes(data))


_LITTLE_ENDIAN = b'\x00\x01'  # the XCDR1 encapsulation every ROS 2 writer on x86 and ARM sends


@cache
def deserializer(typename: str) -> Callable[[bytes], object]:
    """``deserialize`` for one type: little-endian CDR through the type's generated decoder, big-endian
    (which no ROS 2 writer on x86 or ARM sends) through rosbags'."""
    decode = _codec(typename).decode

    def decoded(data: bytes) -> object:
        try:
            if data[:2] != _LITTLE_ENDIAN:
                return typestore().deserialize_cdr(data, typename)
            return decode(data)
        except Exception as err:  # rosbags raises several kinds for malformed data
            raise MessageTypeError(f'cannot deserialize a {typename}: {err}') from err

    return decoded


def _idl_type(node: tuple[int, Any]) -> object:
    kind, detail = node
    if kind == _NODE_BASE:
        base, bound = detail
        if base == 'string' and bound:
            return idl.bounded_str[bound]  # type: ignore[misc]  # cyclonedds' types index at run time
        return _BASE_IDL[base]
    if kind == _NODE_NAME:
        return idl_struct(detail)
    inner, size = detail
    if kind == _NODE_ARRAY:
        return idl.array[_idl_type(inner), size]  # type: ignore[misc]
    return idl.sequence[_idl_type(inner), size] if size else idl.sequence[_idl_type(inner)]  # type: ignore[misc]


@cache
def idl_struct(typename: str) -> type[IdlStruct]:
    """A keyless, final (XCDR1) IdlStruct laid out like ``typename``, named as ROS 2 names it."""
    with _LOCK:
        fields = {name: _idl_type(node) for name, node in _fields(typename)}
        if not fields:
            # IDL forbids empty structs; rosidl adds this placeholder for empty messages.
            fields = {'structure_needs_at_least_one_member': idl.uint8}
        name = dds_type_name(typename)
        struct: type[IdlStruct] = make_idl_struct(name.replace('::', '_'), name, fields)
        return struct


_SERVICE_FOLDER = Path(__file__).resolve().parent / 'srv'
_SERVICE_PARTS = ('_Request', '_Response', '_Event')


def _parsed_part(text: str, package: str) -> tuple[list[Any], list[Any]]:
    """Constants and fields of one half of a .srv; relative type names resolve within ``package``."""
    # rosbags parses .msg text only, and files any name under pkg/msg/: parse the half as a message there.
    (definition,) = get_types_from_msg(text, f'{package}/msg/ServicePart').values()
    return cast(tuple[list[Any], list[Any]], definition)


@cache
def _service_definitions() -> dict[str, Any]:
    """Every service in dds/srv as rosidl describes it: ``Name_Request``, ``Name_Response``, ``Name_Event``,
    and ``Name`` itself, whose fields are the three (the service type description that its hash covers)."""
    types: dict[str, Any] = {}
    for path in sorted(_SERVICE_FOLDER.glob('*/*.srv')):
        package = path.parent.name
        typename = f'{package}/srv/{path.stem}'
        request, response = path.read_text(encoding='utf-8').split('\n---\n')
        types[f'{typename}_Request'] = _parsed_part(request, package)
        types[f'{typename}_Response'] = _parsed_part(response, package)
        types[f'{typename}_Event'] = ([], [
            ('info', (_NODE_NAME, 'service_msgs/msg/ServiceEventInfo')),
            ('request', (_NODE_SEQUENCE, ((_NODE_NAME, f'{typename}_Request'), 1))),
            ('response', (_NODE_SEQUENCE, ((_NODE_NAME, f'{typename}_Response'), 1))),
        ])
        types[typename] = ([], [('request_message', (_NODE_NAME, f'{typename}_Request')),
                                ('response_message', (_NODE_NAME, f'{typename}_Response')),
                                ('event_message', (_NODE_NAME, f'{typename}_Event'))])
    with _LOCK:
        typestore().register(types)
    return types


def _register_services(typename: str) -> None:
    """Put the backend's services into the typestore before the first look-up of one of their types."""
    if '/srv/' in typename:
        _service_definitions()


@cache
def framed_idl_struct(typename: str) -> type[IdlStruct]:
    """The IdlStruct of a service topic (``pkg/srv/Name_Request`` or ``_Response``) as rmw_cyclonedds frames it.

    Cyclone checks each sample written or received against its topic's type, so the type
    holds the request header that precedes the body: ``guid`` (uint64, the client id) and
    ``seq`` (int64), named as in rmw_cyclonedds' ``cdds_request_header_t``.
    """
    with _LOCK:
        fields: dict[str, object] = {'guid': idl.uint64, 'seq': idl.int64}
        fields.update((name, _idl_type(node)) for name, node in _fields(typename))
        name = dds_type_name(typename)
        struct: type[IdlStruct] = make_idl_struct(name.replace('::', '_') + '_framed', name, fields)
        return struct
