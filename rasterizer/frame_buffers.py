"""Per-frame image buffers, reused once nothing outside holds them.

A 1920x1080 frame allocates about 100 MB of fresh arrays (colour, depth,
face ids, the fill's triangle ids, the 8-bit pixels). The operating system
hands fresh memory out as zeroed pages on first touch, so each frame pays
for zeroing what the kernels overwrite at once: at 1 thread that is about
5 ms of a 10 ms resolve (`benchmarks/frame_buffers.py` measures it). A
Python user who renders in a loop drops each result before long, so its
arrays can serve a later frame.

`empty(shape, dtype)` is `np.empty` for callers that write every element
(the same contract): for arrays of at least `MIN_BYTES` it first looks for a
kept array of that shape and type that no one else references (CPython's
reference count says so: a caller's result, or any view of it, a PIL image
sharing it, keeps it referenced), and otherwise allocates and keeps the new
one, up to `KEEP` per shape and type (three: a loop renders frame n + 1
while it still holds frame n, and the fill's triangle ids and the face ids
share a shape and type). The pool is
bounded by `MAX_BYTES` in all, the least recently used shapes dropped first.
The values an array held before are never read: every kernel that takes an
`empty` buffer writes every element, as with `np.empty`.

Thread-safe: the search and the hand-out happen under one lock, and an array
handed out is referenced by its caller from then on, so two threads never
get the same array.
"""

from __future__ import annotations

import math
import sys
import threading
from collections import OrderedDict

import numpy as np

#: Smaller arrays come from np.empty (the allocator reuses small blocks itself).
MIN_BYTES = 1 << 20
#: Arrays kept per shape and type.
KEEP = 3
#: Bytes kept in all (least recently used shapes dropped first).
MAX_BYTES = 1 << 30

_lock = threading.Lock()
_kept: OrderedDict[tuple, list[np.ndarray]] = OrderedDict()
# References to a free kept array inside `_take`: the list's, the loop
# variable's and getrefcount's own argument.
_FREE_REFCOUNT = 3


def empty(shape, dtype=np.float64) -> np.ndarray:
    """An uninitialized C-contiguous array, like `np.empty(shape, dtype)`,
    possibly one a dropped result used before."""
    shape = (int(shape),) if np.isscalar(shape) else tuple(int(s) for s in shape)
    dtype = np.dtype(dtype)
    # math.prod of Python ints: np.prod would build an array per call (a
    # render asks for about twenty buffers).
    if math.prod(shape) * dtype.itemsize < MIN_BYTES:
        return np.empty(shape, dtype)
    key = (shape, dtype.str)
    with _lock:
        return _take(key, shape, dtype)


def _take(key, shape, dtype) -> np.ndarray:
    arrays = _kept.get(key)
    if arrays is not None:
        _kept.move_to_end(key)
        for a in arrays:
            if sys.getrefcount(a) == _FREE_REFCOUNT:
                return a
    fresh = np.empty(shape, dtype)
    arrays = _kept.setdefault(key, [])
    arrays.append(fresh)
    if len(arrays) > KEEP:
        del arrays[0]  # the oldest, still held by its user: no longer ours to reuse
    _trim()
    return fresh


def _trim() -> None:
    total = sum(a.nbytes for arrays in _kept.values() for a in arrays)
    while total > MAX_BYTES and len(_kept) > 1:
        _, arrays = _kept.popitem(last=False)
        total -= sum(a.nbytes for a in arrays)


def kept_bytes() -> int:
    """Bytes the pool holds (in use by callers or free)."""
    with _lock:
        return sum(a.nbytes for arrays in _kept.values() for a in arrays)


def clear() -> None:
    """Forget every kept array (those in use stay valid with their users)."""
    with _lock:
        _kept.clear()


__all__ = ["KEEP", "MAX_BYTES", "MIN_BYTES", "clear", "empty", "kept_bytes"]
