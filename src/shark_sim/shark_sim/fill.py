"""Compiled stores into preallocated messages (:mod:`shark_types.wire`): a writer's numbers, a stamp.

The simulator's frequent outputs make their numbers and their message bytes in one
compiled call each; these are the stores such a call ends with, the same as a
:class:`shark_types.wire.Writer` call and :meth:`shark_types.wire.Template.stamp` from Python.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shark_sim.jit import cached_njit

_NS = 1_000_000_000
_SEC_MIN, _SEC_MAX = -(2**31), 2**31 - 1  # builtin_interfaces/Time's sec is an int32


@cached_njit(nogil=True)
def write_into(target: NDArray[np.float64], index: NDArray[np.intp], values: NDArray[np.float64], first: int) -> None:
    """Store ``values[first:]``, as many as ``index`` has, at ``target[index]``: a Writer's target and index."""
    for k in range(index.shape[0]):
        target[index[k]] = values[first + k]


@cached_njit(nogil=True)
def stamp_into(words: NDArray[np.int32], slots: NDArray[np.intp], ns: int) -> None:
    """Set every stamp of a message to ``ns`` nanoseconds: ``sec`` at each of ``slots`` of its 32-bit ``words``
    (:meth:`shark_types.wire.Template.stamp_words`), ``nanosec`` in the word after; floor division, as divmod.

    Raises:
        ValueError: ``sec`` does not fit its int32 (as struct's packing refuses it).

    """
    sec = ns // _NS
    if not _SEC_MIN <= sec <= _SEC_MAX:
        raise ValueError('stamp: sec beyond builtin_interfaces/Time int32 range')
    nanosec = ns - sec * _NS
    for k in range(slots.shape[0]):
        words[slots[k]] = sec
        words[slots[k] + 1] = nanosec
