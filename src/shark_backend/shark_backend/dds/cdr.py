"""CDR (XCDR1, little endian) codecs for the DDS backend, one pair of generated functions per message type.

rosbags' serializer calls one function per nested message, looking each up in the
typestore, and sizes the message in a pass of its own before it writes it; a JointState
setpoint took 10 us to encode and 14 us to decode that way, most of a setpoint's
latency beyond the transport's. The functions here are generated once per type from
the same field definitions with every nested message inlined, so the offsets of a run
of fixed-size fields are known when the code is written: such a run is one
``struct`` call, and only strings and sequences leave an alignment to work out as it
runs. The bytes are rosbags' for the same message (a test holds them to it for every
type in the store), and decoding gives rosbags' message classes.

Positions and alignments are in bytes; CDR aligns each number to its own size, counted
from the end of the 4-byte encapsulation header.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shark_types import typestore

_NODE_BASE, _NODE_NAME, _NODE_ARRAY, _NODE_SEQUENCE = 1, 2, 3, 4  # rosbags' Nodetype
HEADER = b'\x00\x01\x00\x00'  # XCDR1, little endian, no options
# struct's codes (standard sizes, no implicit alignment under '<'): rosbags' 'byte' is signed, 'char' unsigned.
_FORMATS = {'bool': '?', 'byte': 'b', 'char': 'B', 'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H',
            'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q', 'float32': 'f', 'float64': 'd'}
# The dtypes rosbags decodes numeric arrays into.
_DTYPES = {'bool': np.dtype(np.bool_), 'byte': np.dtype(np.byte), 'char': np.dtype(np.uint8),
           **{name: np.dtype(name) for name in ('int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64',
                                                'uint64', 'float32', 'float64')}}
# Written from: a byte array takes 0 to 255, as rosidl's and the backend's message classes hold it (uint8).
_WRITE_DTYPES = {**_DTYPES, 'byte': np.dtype(np.uint8)}
_STRING_ALIGNMENT = 4  # a string is its uint32 length, then its bytes and a NUL
_MINIMUM_STRING = 5  # the fewest bytes a string takes: its length and the NUL


class CodecError(ValueError):
    """A message does not fit its type, or bytes are not a message of it."""


@dataclass(frozen=True)
class Codec:
    """One type's CDR functions: ``encode(message) -> bytes`` (header included) and ``decode(data) -> message``
    (header included; rosbags' class of the type)."""

    encode: Callable[[object], bytes]
    decode: Callable[[bytes], object]


def _size(base: str) -> int:
    return struct.calcsize(_FORMATS[base])


def numbers(value: object, dtype: np.dtype[Any], length: int | None, name: str) -> np.ndarray:
    """``value`` (an array, a list, or bytes) as a 1-D array of ``dtype``, of ``length`` elements if given."""
    if isinstance(value, np.ndarray) and value.dtype == dtype:
        array = value
    elif isinstance(value, (bytes, bytearray, memoryview)):
        array = np.frombuffer(value, dtype=dtype)
    else:
        array = np.asarray(value, dtype=dtype)
    if array.ndim != 1:
        raise CodecError(f'{name}: a sequence of numbers expected, got an array of shape {array.shape}')
    if length is not None and len(array) != length:
        raise CodecError(f'{name}: {length} elements expected, got {len(array)}')
    return array


def short_data(name: str, need: int, have: int) -> CodecError:
    """The error for bytes that end inside ``name`` (``have`` is below 0 when they end in its padding)."""
    return CodecError(f'{name}: {need} bytes needed, {max(have, 0)} left')


@dataclass
class _Alignment:
    """What the generated code knows of the position while it is written: position = phase (mod modulus)."""

    modulus: int = 8
    phase: int = 0

    def static_pad(self, alignment: int) -> int | None:
        """The padding before an item of ``alignment`` when it is known now, else None."""
        if self.modulus >= alignment:
            return -self.phase % alignment
        return None

    def advance(self, size: int) -> None:
        self.phase = (self.phase + size) % self.modulus

    def aligned_to(self, modulus: int = 1) -> None:
        """From here the position is known only to be a multiple of ``modulus`` (1: nothing is known)."""
        self.modulus, self.phase = modulus, 0


@dataclass
class _Source:
    """Lines of generated code and the objects they name."""

    lines: list[str] = field(default_factory=list)
    names: dict[str, object] = field(default_factory=dict)
    counter: int = 0

    def name(self, prefix: str, value: object | None = None) -> str:
        self.counter += 1
        label = f'{prefix}{self.counter}'
        if value is not None:
            self.names[label] = value
        return label

    def emit(self, depth: int, line: str) -> None:
        self.lines.append('    ' * depth + line)


def _fields(typename: str) -> list[tuple[str, tuple[int, Any]]]:
    return list(typestore().fielddefs[typename][1])


class _Run:
    """What the encoder and the decoder share: the code written so far, and the run of fixed-size fields
    pending as one ``struct`` layout, its padding included."""

    def __init__(self, source: _Source, depth: int, at: _Alignment) -> None:
        self.src = source
        self.depth = depth
        self.at = at
        self.formats: list[str] = []

    def flush(self) -> None:
        raise NotImplementedError

    def _dynamic_align(self, alignment: int, depth: int) -> None:
        """Code at ``depth`` that aligns ``pos`` to ``alignment`` as it runs."""
        raise NotImplementedError

    def align(self, alignment: int) -> None:
        """Pad to ``alignment``: inside the run where the position is known, else in code, after the run."""
        pad = self.at.static_pad(alignment)
        if pad is not None:
            self.formats.append('x' * pad)
            self.at.advance(pad)
            return
        self.flush()
        self._dynamic_align(alignment, self.depth)
        self.at.aligned_to(alignment)


class _Encoder(_Run):
    """Writes ``encode`` for one type: chunks of bytes appended to ``out``, ``pos`` counted from the header's end."""

    def __init__(self, source: _Source, depth: int, at: _Alignment) -> None:
        super().__init__(source, depth, at)
        self.values: list[str] = []

    def flush(self) -> None:
        if not self.formats:
            return
        layout = struct.Struct('<' + ''.join(self.formats))
        if self.values:
            packer = self.src.name('S', layout)
            self.src.emit(self.depth, f'out.append({packer}.pack({", ".join(self.values)}))')
        else:
            self.src.emit(self.depth, f'out.append({self.src.name("Z", bytes(layout.size))})')
        self.src.emit(self.depth, f'pos += {layout.size}')
        self.formats, self.values = [], []

    def _dynamic_align(self, alignment: int, depth: int) -> None:
        pad_name = self.src.name('pad')
        self.src.emit(depth, f'{pad_name} = -pos & {alignment - 1}')
        self.src.emit(depth, f'if {pad_name}:')
        self.src.emit(depth + 1, f'out.append(ZEROS[{pad_name}])')
        self.src.emit(depth + 1, f'pos += {pad_name}')

    def primitive(self, expr: str, base: str) -> None:
        size = _size(base)
        self.align(size)
        self.formats.append(_FORMATS[base])
        self.values.append(expr)
        self.at.advance(size)

    def string(self, expr: str) -> None:
        encoded = self.src.name('b')
        self.src.emit(self.depth, f'{encoded} = {expr}.encode()')
        self.primitive(f'len({encoded}) + 1', 'uint32')
        self.flush()
        self.src.emit(self.depth, f'out.append({encoded})')
        self.src.emit(self.depth, 'out.append(NUL)')
        self.src.emit(self.depth, f'pos += len({encoded}) + 1')
        self.at.aligned_to()

    def node(self, expr: str, node: tuple[int, Any], label: str) -> None:
        kind, detail = node
        if kind == _NODE_BASE:
            if detail[0] == 'string':
                self.string(expr)
            else:
                self.primitive(expr, detail[0])
        elif kind == _NODE_NAME:
            for name, inner in _fields(detail):
                self.node(f'{expr}.{name}', inner, f'{label}.{name}')
        elif kind == _NODE_ARRAY:
            self.array(expr, detail[0], detail[1], label)
        else:
            self.sequence(expr, detail[0], label)

    def array(self, expr: str, element: tuple[int, Any], length: int, label: str) -> None:
        if element[0] == _NODE_BASE and element[1][0] != 'string':
            base = element[1][0]
            self.align(_size(base))
            self.flush()
            self.src.emit(self.depth, f'out.append(numbers({expr}, {self._dtype(base)}, {length}, '
                                      f'{label!r}).tobytes())')
            self.src.emit(self.depth, f'pos += {length * _size(base)}')
            self.at.advance(length * _size(base))
            return
        items = self.src.name('items')
        self.src.emit(self.depth, f'{items} = {expr}')
        self.src.emit(self.depth, f'if len({items}) != {length}:')
        self.src.emit(self.depth + 1, f'raise CodecError("{label}: {length} elements expected, got " '
                                      f'+ str(len({items})))')
        self._each(items, element, label)

    def sequence(self, expr: str, element: tuple[int, Any], label: str) -> None:
        if element[0] == _NODE_BASE and element[1][0] != 'string':
            base = element[1][0]
            size = _size(base)
            array = self.src.name('a')
            self.src.emit(self.depth, f'{array} = numbers({expr}, {self._dtype(base)}, None, {label!r})')
            self.primitive(f'len({array})', 'uint32')
            if size > _STRING_ALIGNMENT:  # the first element's alignment, written only when there is one
                pad = self.at.static_pad(size)
                self.flush()
                if pad is None:
                    self.src.emit(self.depth, f'if len({array}):')
                    self._dynamic_align(size, self.depth + 1)
                elif pad:
                    self.src.emit(self.depth, f'if len({array}):')
                    self.src.emit(self.depth + 1, f'out.append(ZEROS[{pad}])')
                    self.src.emit(self.depth + 1, f'pos += {pad}')
            else:
                self.flush()
            self.src.emit(self.depth, f'out.append({array}.tobytes())')
            self.src.emit(self.depth, f'pos += len({array}) * {size}')
            self.at.aligned_to(min(size, _STRING_ALIGNMENT))
            return
        items = self.src.name('items')
        self.src.emit(self.depth, f'{items} = {expr}')
        self.primitive(f'len({items})', 'uint32')
        self._each(items, element, label)

    def _each(self, items: str, element: tuple[int, Any], label: str) -> None:
        """A loop over ``items`` (strings or messages), each written from an unknown alignment."""
        self.flush()
        item = self.src.name('item')
        self.src.emit(self.depth, f'for {item} in {items}:')
        inner = _Encoder(self.src, self.depth + 1, _Alignment(1, 0))
        inner.node(item, element, f'{label}[]')
        inner.flush()
        self.at.aligned_to()

    def _dtype(self, base: str) -> str:
        return self.src.name('D', _WRITE_DTYPES[base])


class _Decoder(_Run):
    """Writes ``decode`` for one type: values read from ``data`` at ``pos``, counted from the buffer's start."""

    def __init__(self, source: _Source, depth: int, at: _Alignment) -> None:
        super().__init__(source, depth, at)
        self.targets: list[str] = []
        # Messages built from the run's values, once it is read: a nested message does not end a run.
        self.constructions: list[str] = []

    def flush(self) -> None:
        if self.formats:
            layout = struct.Struct('<' + ''.join(self.formats))
            if self.targets:
                unpacker = self.src.name('S', layout)
                self.src.emit(self.depth, f'{", ".join(self.targets)}, = {unpacker}.unpack_from(data, pos)')
            else:
                self.src.emit(self.depth, f'if pos + {layout.size} > len(data):')
                self.src.emit(self.depth + 1, f'raise short_data("padding", {layout.size}, len(data) - pos)')
            self.src.emit(self.depth, f'pos += {layout.size}')
        for line in self.constructions:
            self.src.emit(self.depth, line)
        self.formats, self.targets, self.constructions = [], [], []

    def _dynamic_align(self, alignment: int, depth: int) -> None:
        # Positions count from the buffer's start, 4 bytes before the payload CDR aligns to.
        if alignment == 8:
            self.src.emit(depth, 'pos = ((pos + 3) & -8) + 4')
        else:
            self.src.emit(depth, f'pos = (pos + {alignment - 1}) & -{alignment}')

    def primitive(self, base: str) -> str:
        size = _size(base)
        self.align(size)
        target = self.src.name('v')
        self.formats.append(_FORMATS[base])
        self.targets.append(target)
        self.at.advance(size)
        return target

    def string(self, label: str) -> str:
        length = self.primitive('uint32')
        self.flush()
        end, target = self.src.name('end'), self.src.name('v')
        self.src.emit(self.depth, f'{end} = pos + {length}')
        self.src.emit(self.depth, f'if not 0 < {length} <= len(data) - pos or data[{end} - 1]:')
        self.src.emit(self.depth + 1, f'raise CodecError("{label}: a string of " + str({length}) + " bytes with its '
                                      f'NUL expected, " + str(len(data) - pos) + " bytes left")')
        self.src.emit(self.depth, f'{target} = str(data[pos:{end} - 1], "utf-8")')
        self.src.emit(self.depth, f'pos = {end}')
        self.at.aligned_to()
        return target

    def node(self, node: tuple[int, Any], label: str) -> str:
        """Code that reads ``node``; the name of the variable that holds it."""
        kind, detail = node
        if kind == _NODE_BASE:
            return self.string(label) if detail[0] == 'string' else self.primitive(detail[0])
        if kind == _NODE_NAME:
            values = [self.node(inner, f'{label}.{name}') for name, inner in _fields(detail)]
            target = self.src.name('m')
            cls = self.src.name('C', typestore().types[detail])
            self.constructions.append(f'{target} = {cls}({", ".join(values)})')
            return target
        if kind == _NODE_ARRAY:
            return self.array(detail[0], detail[1], label)
        return self.sequence(detail[0], label)

    def _numbers(self, base: str, count: str, label: str) -> str:
        size, target = _size(base), self.src.name('v')
        self.src.emit(self.depth, f'if {count} * {size} > len(data) - pos:')
        self.src.emit(self.depth + 1, f'raise short_data({label!r}, {count} * {size}, len(data) - pos)')
        self.src.emit(self.depth, f'{target} = frombuffer(data, {self.src.name("D", _DTYPES[base])}, {count}, pos)')
        self.src.emit(self.depth, f'pos += {count} * {size}')
        return target

    def array(self, element: tuple[int, Any], length: int, label: str) -> str:
        if element[0] == _NODE_BASE and element[1][0] != 'string':
            base = element[1][0]
            self.align(_size(base))
            self.flush()
            target = self._numbers(base, str(length), label)
            self.at.advance(length * _size(base))
            return target
        return self._each(element, str(length), label)

    def sequence(self, element: tuple[int, Any], label: str) -> str:
        count = self.primitive('uint32')
        self.flush()
        if element[0] == _NODE_BASE and element[1][0] != 'string':
            base = element[1][0]
            size = _size(base)
            if size > _STRING_ALIGNMENT:
                pad = self.at.static_pad(size)
                if pad is None:
                    self.src.emit(self.depth, f'if {count}:')
                    self._dynamic_align(size, self.depth + 1)
                elif pad:
                    self.src.emit(self.depth, f'if {count}:')
                    self.src.emit(self.depth + 1, f'pos += {pad}')
            target = self._numbers(base, count, label)
            self.at.aligned_to(min(size, _STRING_ALIGNMENT))
            return target
        least = _MINIMUM_STRING if element[0] == _NODE_BASE else 1
        self.src.emit(self.depth, f'if {count} * {least} > len(data) - pos:')
        self.src.emit(self.depth + 1, f'raise short_data({label!r}, {count} * {least}, len(data) - pos)')
        return self._each(element, count, label)

    def _each(self, element: tuple[int, Any], count: str, label: str) -> str:
        self.flush()
        target = self.src.name('v')
        self.src.emit(self.depth, f'{target} = []')
        self.src.emit(self.depth, f'for _ in range({count}):')
        inner = _Decoder(self.src, self.depth + 1, _Alignment(1, 0))
        value = inner.node(element, f'{label}[]')
        inner.flush()
        self.src.emit(self.depth + 1, f'{target}.append({value})')
        self.at.aligned_to()
        return target


_COMMON = {'numbers': numbers, 'short_data': short_data, 'CodecError': CodecError, 'frombuffer': np.frombuffer,
           'NUL': b'\x00', 'ZEROS': tuple(bytes(n) for n in range(8))}


def _compiled(source: _Source, name: str) -> Callable[..., Any]:
    namespace: dict[str, Any] = {**_COMMON, **source.names}
    exec(compile('\n'.join(source.lines), f'<cdr {name}>', 'exec'), namespace)
    return namespace[name]


def codec(typename: str) -> Codec:
    """The generated functions of ``typename`` (``pkg/msg/Name``, in the shared typestore)."""
    top = (_NODE_NAME, typename)
    encoding = _Source()
    encoding.emit(0, 'def encode(message):')
    encoding.emit(1, 'out = [HEADER]')
    encoding.emit(1, 'pos = 0')
    encoder = _Encoder(encoding, 1, _Alignment())
    encoder.node('message', top, typename)
    encoder.flush()
    encoding.emit(1, "return b''.join(out)")
    encoding.names['HEADER'] = HEADER

    decoding = _Source()
    decoding.emit(0, 'def decode(data):')
    decoding.emit(1, 'pos = 4')
    decoder = _Decoder(decoding, 1, _Alignment())
    result = decoder.node(top, typename)
    decoder.flush()
    decoding.emit(1, f'return {result}, pos')

    decode_at = _compiled(decoding, 'decode')

    def decode(data: bytes) -> object:
        try:
            message, end = decode_at(data)
        except (struct.error, ValueError) as err:  # a run or an array past the end; UTF-8 that is not
            raise CodecError(str(err)) from err
        if end + 3 < len(data):  # what follows is at most the padding to a whole word
            raise CodecError(f'{len(data) - end} bytes after the end of the message')
        return message

    return Codec(encode=_compiled(encoding, 'encode'), decode=decode)
