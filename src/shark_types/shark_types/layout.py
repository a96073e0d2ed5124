"""Where each field of a serialized ROS 2 message sits: byte offsets from one sample.

Plain little-endian CDR (XCDR1) lays a message out field by field, each aligned to
its own size counted from after the 4-byte encapsulation header. Strings and
sequences carry a uint32 length first, so offsets depend on those lengths, which one
sample fixes: every message with the same lengths shares the sample's layout. The
bag tools read many messages through it (:mod:`shark_bag.columns`); the simulator
writes its messages through it (:mod:`shark_types.wire`).

Paths are dotted attribute names; an element of a sequence of messages is
``name[i]`` (``transforms[2].transform.rotation.w``); a numeric sequence or fixed
array is one field with its element count.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rosbags.typesys.store import Typestore

_NODE_BASE, _NODE_NAME, _NODE_ARRAY, _NODE_SEQUENCE = 1, 2, 3, 4
CDR_HEADER = 4  # encapsulation kind and options; CDR alignment counts from after it
_LITTLE_ENDIAN_KINDS = (b'\x00\x01', b'\x00\x03')  # CDR_LE, PL_CDR_LE
DTYPES = {'bool': 'b1', 'int8': 'i1', 'uint8': 'u1', 'byte': 'u1', 'char': 'u1', 'int16': 'i2', 'uint16': 'u2',
          'int32': 'i4', 'uint32': 'u4', 'int64': 'i8', 'uint64': 'u8', 'float32': 'f4', 'float64': 'f8'}


class VariableLayoutError(Exception):
    """The sample fixes no layout (big-endian, shorter than its definition, or a field of no fixed size)."""


@dataclass(frozen=True)
class Field:
    """A numeric field, fixed array or numeric sequence in a serialized message."""

    offset: int  # bytes from the start of the serialized message
    dtype: str  # numpy little-endian type code without the byte order
    count: int  # 0 for a scalar, else the number of elements


@dataclass(frozen=True)
class Layout:
    """The fields of one sample, and the offsets of its length prefixes (strings and sequences)."""

    fields: dict[str, Field]
    lengths: list[tuple[int, int]]  # (offset, value) of each uint32 length the layout depends on
    size: int


def _align(position: int, size: int) -> int:
    return position + (-(position - CDR_HEADER) % size)


def _length(sample: bytes, position: int) -> int:
    if position + 4 > len(sample):
        raise VariableLayoutError('shorter than its definition')
    return int.from_bytes(sample[position:position + 4], 'little')


class _Walker:
    def __init__(self, store: Typestore, sample: bytes) -> None:
        self.store = store
        self.sample = sample
        self.fields: dict[str, Field] = {}
        self.lengths: list[tuple[int, int]] = []

    def prefix(self, position: int) -> tuple[int, int]:
        position = _align(position, 4)
        count = _length(self.sample, position)
        self.lengths.append((position, count))
        return position + 4, count

    def numeric(self, path: str, position: int, base: str, count: int) -> int:
        dtype = DTYPES[base]
        position = _align(position, int(dtype[1]))
        self.fields[path] = Field(position, dtype, count)
        return position + int(dtype[1]) * max(count, 1)

    def element(self, path: str, node: int, detail: Any, position: int) -> int:
        if node == _NODE_NAME:
            return self.message(detail, position, f'{path}.')
        if node == _NODE_BASE and detail[0] == 'string':
            position, length = self.prefix(position)
            return position + length
        if node == _NODE_BASE and detail[0] in DTYPES:
            return self.numeric(path, position, detail[0], 0)
        raise VariableLayoutError(path)

    def message(self, typename: str, position: int, prefix: str) -> int:
        members: list[tuple[str, Any]] = list(self.store.fielddefs[typename][1])
        for name, (node, detail) in members:
            path = f'{prefix}{name}'
            if node in (_NODE_ARRAY, _NODE_SEQUENCE):
                (inner, inner_detail), count = detail
                if node == _NODE_SEQUENCE:
                    position, count = self.prefix(position)
                    if count == 0:
                        continue  # no elements, no padding: the field takes nothing
                if inner == _NODE_BASE and inner_detail[0] in DTYPES:
                    position = self.numeric(path, position, inner_detail[0], int(count))
                    continue
                for i in range(int(count)):
                    position = self.element(f'{path}[{i}]', inner, inner_detail, position)
            else:
                position = self.element(path, node, detail, position)
        return position


def layout(store: Typestore, typename: str, sample: bytes) -> Layout:
    """The layout of ``sample``, a serialized ``typename``; raises VariableLayoutError if it fixes none."""
    if sample[:2] not in _LITTLE_ENDIAN_KINDS:
        raise VariableLayoutError('big-endian CDR')
    walker = _Walker(store, sample)
    end = walker.message(typename, CDR_HEADER, '')
    if end > len(sample):
        raise VariableLayoutError('shorter than its definition')
    return Layout(walker.fields, walker.lengths, end)
