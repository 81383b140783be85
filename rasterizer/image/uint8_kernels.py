"""The kernel of `image.uint8_table`: bytes by thresholds, in parallel."""

from __future__ import annotations

import numba

from rasterizer.jit import jit

#: Values per parallel chunk.
_CHUNK = 1 << 14


@jit(parallel=True)
def bytes_by_thresholds(values, bits, table, buckets, base, shift, nan_byte, out):
    """out[i] = the number of k in 1..255 with table[k] <= values[i] (table:
    256 increasing float64, entry 0 unused); NaN gets `nan_byte`.

    `bits` is `values` seen as int64. Between table[1] and table[255] the
    value's bits shifted right by `shift`, minus `base`, index `buckets`:
    the count at the start of that bucket of float64 values, which the
    value's own count exceeds only by the thresholds inside the bucket
    (rarely more than one), counted on from there."""
    n = values.shape[0]
    first, last = table[1], table[255]
    for c in numba.prange((n + _CHUNK - 1) // _CHUNK):
        start = c * _CHUNK
        stop = min(n, start + _CHUNK)
        for i in range(start, stop):
            x = values[i]
            if x != x:
                out[i] = nan_byte
            elif x < first:
                out[i] = 0
            elif x >= last:
                out[i] = 255
            else:
                b = buckets[(bits[i] >> shift) - base]
                while table[b + 1] <= x:
                    b += 1
                out[i] = b
