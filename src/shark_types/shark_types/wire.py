"""Messages as preallocated CDR bytes, filled from numpy: no message objects per sample.

A :class:`Template` is one serialized message of fixed layout (frame ids, names and
sequence lengths set once); :meth:`Template.writer` gives a :class:`Writer` that puts
an array of numbers into chosen fields at the offsets :func:`shark_types.layout.layout`
found, the reverse of :mod:`shark_bag.columns`' decoder. The bytes are what rosbags'
``serialize_cdr`` gives for the same message, and both backends publish them as they
are (rclpy Jazzy's ``Publisher.publish`` takes serialized bytes).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shark_types import typestore
from shark_types.layout import DTYPES, layout

_NODE_BASE, _NODE_NAME, _NODE_ARRAY = 1, 2, 3  # rosbags' Nodetype
_NS = 1_000_000_000
_TIME = struct.Struct('<iI')  # builtin_interfaces/Time: int32 sec, uint32 nanosec, little-endian CDR


class Writer:
    """Writes values into a fixed set of fields of one dtype.

    CDR aligns every number to its own size, so the fields of one dtype sit on one grid
    of that size: the writer holds a view of the message in that dtype on the grid and
    the fields' places in it, and a write is one indexed store (storing the bytes one by
    one took 2.4 us for ten doubles, this 0.4 us). Compiled code writes the same way:
    ``target[index[k]] = value k`` (:attr:`target`, :attr:`index`).

    Attributes:
        target: The message's bytes viewed as numbers of the writer's dtype, on its grid.
        index: Where each field (or sequence element) is in ``target``, in the writer's order.
        count: How many numbers a write takes.

    """

    def __init__(self, buffer: bytearray, offsets: Sequence[int], dtype: str) -> None:
        self._dtype = np.dtype(f'<{dtype}')
        size = self._dtype.itemsize
        at = np.asarray(offsets, dtype=np.intp)
        self.count = len(at)
        phase = int(at[0]) % size if self.count else 0
        if np.any(at % size != phase):
            msg = f'fields at offsets {at.tolist()} are not aligned alike for {size}-byte numbers (not CDR)'
            raise ValueError(msg)
        self.target = np.frombuffer(buffer, dtype=self._dtype, offset=phase, count=(len(buffer) - phase) // size)
        self.index = (at - phase) // size

    def __call__(self, values: Any) -> None:
        """Store ``values`` (count numbers, converted to the fields' type) into the message."""
        if len(values) != self.count:
            msg = f'{self.count} values expected, got {len(values)}'
            raise ValueError(msg)
        self.target[self.index] = values


class Template:
    """One message type's bytes with every length fixed, and writers into its numeric fields.

    Args:
        typename: ``pkg/msg/Name``.
        fields: Attribute values of the message to lay out: its strings and the lengths
            of its sequences (``{'header.frame_id': 'odom'}``, ``{'position': [0.0] * 6}``),
            and any numbers that never change; dotted paths reach nested fields.

    """

    def __init__(self, typename: str, fields: dict[str, Any]) -> None:
        store = typestore()
        self.typename = typename
        instance = _default(store, typename)
        for path, value in fields.items():
            *parents, leaf = path.split('.')
            target = instance
            for part in parents:
                target = getattr(target, part)
            setattr(target, leaf, value)
        raw = store.serialize_cdr(instance, typename)
        self.fields = layout(store, typename, bytes(raw)).fields
        self._buffer = bytearray(raw)
        stamps = sorted(p[:-len('.sec')] for p in self.fields if p.endswith('stamp.sec') or p == 'clock.sec')
        self._stamp_offsets = [self.fields[f'{p}.sec'].offset for p in stamps]
        for path, offset in zip(stamps, self._stamp_offsets, strict=True):
            if self.fields[f'{path}.nanosec'].offset != offset + _TIME.size // 2:
                msg = f'{typename}: {path} is not a builtin_interfaces/Time (sec, nanosec)'
                raise ValueError(msg)

    def writer(self, paths: Sequence[str]) -> Writer:
        """A writer into these fields, in this order; a numeric sequence or array counts each element."""
        fields = [self.fields[p] for p in paths]
        dtypes = {f.dtype for f in fields}
        if len(dtypes) != 1:
            msg = f'{self.typename}: fields of several types in one writer: {sorted(dtypes)}'
            raise ValueError(msg)
        (dtype,) = dtypes
        size = int(dtype[1])
        offsets = [f.offset + i * size for f in fields for i in range(max(f.count, 1))]
        return Writer(self._buffer, offsets, dtype)

    def stamp(self, ns: int) -> None:
        """Set every stamp of the message (headers, a clock) to ``ns`` nanoseconds."""
        sec, nanosec = divmod(ns, _NS)
        for offset in self._stamp_offsets:  # every message has one or a few: packed directly, no arrays
            _TIME.pack_into(self._buffer, offset, sec, nanosec)

    def stamp_words(self) -> tuple[NDArray[np.int32], NDArray[np.intp]]:
        """The message's bytes as 32-bit words, and the word of each stamp's ``sec`` (its ``nanosec`` the next):
        what compiled code sets a stamp through, as :meth:`stamp` does."""
        words = np.frombuffer(self._buffer, dtype='<i4', count=len(self._buffer) // 4)
        return words, np.array(self._stamp_offsets, dtype=np.intp) // 4

    def payload(self) -> bytes:
        """The message as it stands, CDR bytes to publish."""
        return bytes(self._buffer)


def _default(store: Any, typename: str) -> Any:
    """A rosbags message of ``typename`` with every field at its default (zero, empty)."""
    defaults: dict[str, Any] = {}
    for name, (node, detail) in store.fielddefs[typename][1]:
        if node == _NODE_NAME:
            defaults[name] = _default(store, detail)
        elif node == _NODE_BASE:
            defaults[name] = '' if detail[0] == 'string' else (False if detail[0] == 'bool' else 0)
        elif detail[0][0] == _NODE_BASE and detail[0][1][0] in DTYPES:  # rosbags keeps numbers in numpy
            defaults[name] = np.zeros(detail[1] if node == _NODE_ARRAY else 0, dtype=f'<{DTYPES[detail[0][1][0]]}')
        else:
            defaults[name] = []
    return store.types[typename](**defaults)
