"""Numeric columns of many CDR messages of one type, decoded at once with numpy.

A topic's messages nearly always share one byte layout: the same frame ids, so
every field sits at the same offset in every message. The offsets come from the
type's definition in the typestore and one sample message; the messages are then
stacked into one (messages, bytes) array and each wanted field is one strided view.
Messages whose layout differs (another frame id or sequence length) are decoded one
by one with rosbags' deserializer, so the result never depends on which path ran.
The layout itself is :func:`shark_types.layout.layout`, which the simulator's
encoder shares.

Field paths are dotted attribute names (``pose.pose.position.x``); a fixed array
field (``orientation_covariance``) gives a (messages, length) column.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.typesys.store import Typestore

from shark_types.layout import DTYPES, VariableLayoutError, layout

_NODE_BASE, _NODE_NAME, _NODE_ARRAY = 1, 2, 3


def _members(store: Typestore, typename: str) -> list[tuple[str, Any]]:
    """(name, (node type, detail)) of each field; the detail's shape depends on the node type."""
    members: list[tuple[str, Any]] = list(store.fielddefs[typename][1])
    return members


def _dtype_of(store: Typestore, typename: str, path: str) -> str:
    """The little-endian numpy type of a numeric field or fixed array, by its path."""
    *parents, leaf = path.split('.')
    for part in parents:
        detail = dict(_members(store, typename)).get(part)
        if detail is None or detail[0] != _NODE_NAME:
            break
        typename = detail[1]
    else:
        node, detail = dict(_members(store, typename)).get(leaf, (None, None))
        base = detail[0][1][0] if node == _NODE_ARRAY and detail[0][0] == _NODE_BASE else (
            detail[0] if node == _NODE_BASE else None)
        if base in DTYPES:
            return f'<{DTYPES[base]}'
    msg = f'{typename}: no numeric field {path!r}'
    raise KeyError(msg)


def _one_by_one(store: Typestore, typename: str, raws: Sequence[bytes], dtypes: dict[str, str]
                ) -> dict[str, NDArray[Any]]:
    rows: dict[str, list[Any]] = {path: [] for path in dtypes}
    for raw in raws:
        msg = store.deserialize_cdr(raw, typename)
        for path, values in rows.items():
            value = msg
            for part in path.split('.'):
                value = getattr(value, part)
            values.append(value)
    return {path: np.array(values, dtype=dtypes[path]) for path, values in rows.items()}


def decode_columns(store: Typestore, typename: str, raws: Sequence[bytes], paths: Sequence[str]
                   ) -> dict[str, NDArray[Any]]:
    """The fields ``paths`` of every message in ``raws`` (CDR bytes of ``typename``), one array each.

    Raises:
        KeyError: a path names no numeric field or fixed array of the type.

    """
    dtypes = {path: _dtype_of(store, typename, path) for path in paths}
    if not raws:
        return {path: np.zeros(0, dtype=dtype) for path, dtype in dtypes.items()}
    try:
        sample = layout(store, typename, raws[0])
    except VariableLayoutError:
        return _one_by_one(store, typename, raws, dtypes)
    size = len(raws[0])
    if any(len(raw) != size for raw in raws):
        return _one_by_one(store, typename, raws, dtypes)
    table = np.frombuffer(b''.join(raws), dtype=np.uint8).reshape(len(raws), size)
    same = bool(np.all(table[:, :2] == table[0, :2]))
    for offset, length in sample.lengths:
        same = same and bool(np.all(table[:, offset:offset + 4].copy().view('<u4') == length))
    if not same:
        return _one_by_one(store, typename, raws, dtypes)
    out: dict[str, NDArray[Any]] = {}
    for path in paths:
        field = sample.fields[path]
        width = int(field.dtype[1]) * max(field.count, 1)
        column = table[:, field.offset:field.offset + width].copy().view(f'<{field.dtype}')
        out[path] = column if field.count else column[:, 0]
    return out


def header_seconds(columns: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Each message's header stamp in s, from its decoded ``header.stamp.sec`` and ``header.stamp.nanosec``."""
    nanoseconds = columns['header.stamp.nanosec'].astype(np.float64)
    seconds: NDArray[np.float64] = columns['header.stamp.sec'].astype(np.float64) + nanoseconds * 1e-9
    return seconds
