"""The kernel of `image.uint8_table`: bytes by thresholds, in parallel."""

from __future__ import annotations

import numba

from rasterizer.jit import jit

#: Values per parallel chunk.
_CHUNK = 1 << 16


@jit
def _bytes_of_range(values, bits, table, buckets, base, shift, nan_byte, out):
    """`bytes_by_thresholds` for one chunk, given as slices: the loop index
    runs from 0, so Numba's wraparound of negative indices drops out and
    LLVM compiles a tight loop. Indexing the whole arrays from `start`
    instead took 21.8 against 7.5 ms for a 1920x1080 image at 1 thread
    (both compiled in one process, medians of 21 calls)."""
    last = buckets.shape[0] - 1
    for i in range(values.shape[0]):
        x = values[i]
        k = min(max((bits[i] >> shift) - base, 0), last)
        b = numba.int64(buckets[k])
        b += table[b + 1] <= x
        out[i] = b if x == x else nan_byte


@jit(parallel=True)
def bytes_by_thresholds(values, bits, table, buckets, base, shift, nan_byte, out):
    """out[i] = the number of k in 1..255 with table[k] <= values[i] (table:
    257 float64, increasing from entry 1 to 255, entry 256 NaN); NaN gets
    `nan_byte`.

    `bits` is `values` seen as int64. The value's bits shifted right by
    `shift`, minus `base`, index `buckets` (clamped to its ends: below the
    first bucket lie only values under table[1], negative ones included,
    beyond the last only values at or over table[255]): the count at the
    bucket's first float64, which the value's own count exceeds by the one
    threshold the bucket may hold."""
    n = values.shape[0]
    for c in numba.prange((n + _CHUNK - 1) // _CHUNK):
        start = c * _CHUNK
        stop = min(n, start + _CHUNK)
        _bytes_of_range(values[start:stop], bits[start:stop], table, buckets, base, shift, nan_byte, out[start:stop])
