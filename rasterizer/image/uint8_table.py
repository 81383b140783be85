"""8-bit display pixels through a table of thresholds: the encode of `display_uint8`, fast.

Without dither, tone curve or normalization, each channel value goes to its
byte on its own, through a fixed chain: exposure, clamp, transfer curve,
`floor(y * 255 + 0.5)` (`image.encode`, `image.quantize`). Every step is
non-decreasing in x, so the chain is a staircase: byte k is reached at one
threshold T_k, the smallest float64 x with f(x) >= k, and

    f(x) = number of k in 1..255 with T_k <= x     (NaN: f(0), as map_range does).

`thresholds(output)` finds the 255 T_k by bisection over the float64 values
(in their bit order), evaluating the reference chain itself, so the table
reproduces its rounding exactly (`reference_bytes` says how, given that
NumPy's SIMD power and libm's can differ in the last bit).
The kernel then finds each value's byte from its float bits: the exponent
and the top mantissa bits pick a bucket (narrow enough to hold at most one
threshold), whose first byte a second table holds, and one comparison with
the next threshold finishes it, without a branch, instead of a power per
value: at 1920x1080 the reference chain takes about 200 ms of
NumPy temporaries on this machine, the table 13 ms at 2 threads and 37 ms
at 1 (docs/performance.md, "of which encode").

`tests/test_uint8_table.py` compares the two on random values, on the floats
next to every threshold and on NaN, infinities, signed zeros, negative and
huge values, for every transfer curve and several exposures.
"""

from __future__ import annotations

import functools

import numpy as np

from rasterizer.scene.schema import OutputSettings

#: Bytes above 0: one threshold each.
LEVELS = 255


def table_applies(output: OutputSettings) -> bool:
    """Whether each value's byte is a non-decreasing function of that value
    alone: no dither, no normalization, and no tone curve. (The Reinhard
    curve x / (1 + x) is not monotone in the last bit: 1 + x rounds up
    where x does not, and where the encoded value lands exactly on a
    half-byte, one float can round up and the next one down.)"""
    from rasterizer.image.quantize import dither_method

    return output.range == "clamp" and output.tone == "none" and dither_method(output.dither) == "none"


#: Copies of each value the reference chain evaluates together (see `reference_bytes`).
_COPIES = 16


def reference_bytes(values: np.ndarray, output: OutputSettings) -> np.ndarray:
    """The reference chain (`image.encode`, `image.quantize`) on a 1-D array
    of channel values, each evaluated as one of `_COPIES` equal neighbours.

    NumPy's power is a SIMD routine where the CPU has one (AVX-512 here),
    whose last bit can differ from the scalar libm pow it uses for an
    array's tail elements, so the same value can round to two bytes by its
    position in the array when it lies within an ulp of a byte boundary.
    Evaluated among equal neighbours, every value takes the SIMD path (or
    the scalar one everywhere, on a CPU without it): one function of the
    value, which the table then applies to every pixel alike."""
    from rasterizer.image.encode import to_display
    from rasterizer.image.quantize import to_uint8

    v = np.asarray(values, dtype=np.float64).reshape(-1, 1, 1)
    pixels = np.repeat(v, _COPIES, axis=1)
    pixels = np.repeat(pixels, 3, axis=2)
    return to_uint8(to_display(pixels, output), dither=False)[:, 0, 0]


def _as_ordered(x: np.ndarray) -> np.ndarray:
    """Non-negative float64 values as int64 keys in the same order."""
    return np.ascontiguousarray(x, dtype=np.float64).view(np.int64)


def _as_float(keys: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(keys, dtype=np.int64).view(np.float64)


@functools.lru_cache(maxsize=16)
def _thresholds(exposure: float, tone: str, encoding: str, gamma: float) -> np.ndarray:
    output = OutputSettings(exposure=exposure, tone=tone, encoding=encoding, gamma=gamma)
    k = np.arange(1, LEVELS + 1)
    # Invariant: f(lo) < k <= f(hi) while hi - lo > 1, over the bit patterns of
    # non-negative floats (f(0) = 0 < k; f(+inf) = 255 >= k, as clamp makes it).
    lo = np.zeros(LEVELS, dtype=np.int64)
    hi = np.full(LEVELS, _as_ordered(np.array([np.inf]))[0], dtype=np.int64)
    while True:
        open_ = hi - lo > 1
        if not open_.any():
            break
        mid = lo + (hi - lo) // 2
        reached = reference_bytes(_as_float(mid), output) >= k
        hi = np.where(open_ & reached, mid, hi)
        lo = np.where(open_ & ~reached, mid, lo)
    table = np.empty(LEVELS + 2, dtype=np.float64)
    table[0] = -np.inf  # unused: the search counts thresholds 1..255
    table[1:LEVELS + 1] = _as_float(hi)
    table[LEVELS + 1] = np.nan  # compares false: a count of 255 stays 255
    # The staircase holds at its edges: the float before each threshold has
    # the byte below it. (Elsewhere monotone steps keep it; the tests probe.)
    steps = table[1:LEVELS + 1]
    before = reference_bytes(np.nextafter(steps, -np.inf), output)
    if np.any(np.diff(steps) <= 0) or np.any(before != k - 1) or np.any(reference_bytes(steps, output) != k):
        return None
    table.flags.writeable = False
    return table


def thresholds(output: OutputSettings) -> np.ndarray | None:
    """(257,) float64: entry k (1..255) is the smallest value whose byte is k
    (entry 0 unused, entry 256 NaN); None if the chain is not a staircase at
    its edges."""
    return _thresholds(float(output.exposure), output.tone, output.encoding, float(output.gamma))


#: Mantissa bits of a value that pick its bucket, tried from the fewest: the
#: first count that leaves at most one threshold in every bucket is used.
BUCKET_BITS = range(6, 17)
#: Buckets at most (one byte each); a curve that needs more keeps the chain.
MAX_BUCKETS = 1 << 20


@functools.lru_cache(maxsize=16)
def _buckets(exposure: float, tone: str, encoding: str, gamma: float):
    """(buckets, base, shift) for `bytes_by_thresholds`, or None: buckets[i]
    is the number of thresholds at or below the first float64 of bucket i, for the
    buckets from the one before table[1]'s to table[255]'s, each holding at
    most one threshold."""
    table = _thresholds(exposure, tone, encoding, gamma)
    if table is None:
        return None
    ends = _as_ordered(table[[1, 255]])
    for bits in BUCKET_BITS:
        shift = 52 - bits
        base = int(ends[0] >> shift) - 1  # bucket 0 lies wholly below table[1]
        size = int(ends[1] >> shift) - base + 1
        if size > MAX_BUCKETS:
            return None
        starts = _as_float(np.arange(base, base + size, dtype=np.int64) << shift)
        counts = np.searchsorted(table[1:LEVELS + 1], starts, side="right")
        inside = np.append(np.diff(counts), LEVELS - counts[-1])
        if inside.max() <= 1:
            counts = counts.astype(np.uint8)  # 0..255: a small table that stays in the L1 cache
            counts.flags.writeable = False
            return counts, base, shift
    return None


@functools.lru_cache(maxsize=16)
def _nan_byte(exposure: float, tone: str, encoding: str, gamma: float) -> int:
    output = OutputSettings(exposure=exposure, tone=tone, encoding=encoding, gamma=gamma)
    return int(reference_bytes(np.array([np.nan]), output)[0])


#: Whether `display_bytes` runs the Numba kernel (and so compiles it, the
#: first time on a machine). A first run that finds the kernel not compiled
#: (`warmup.warm_encode(first_run="numpy")`) turns it off for the process:
#: the table is then applied by a binary search in NumPy, byte for byte the
#: same (f(x) counts the thresholds at or below x), about 10x slower.
_use_kernel = [True]


def use_kernel(on: bool) -> None:
    _use_kernel[0] = bool(on)


def _bytes_by_search(values: np.ndarray, table: np.ndarray, nan_byte: int, out: np.ndarray) -> None:
    """The kernel's result by `np.searchsorted`: the count of thresholds 1..255 at or below x, nan_byte for NaN."""
    found = np.searchsorted(table[1:LEVELS + 1], values, side="right")
    out[:] = np.where(np.isnan(values), nan_byte, found)


def display_bytes(rgb_linear: np.ndarray, output: OutputSettings) -> np.ndarray | None:
    """(H, W, 3) uint8 of linear radiance through `thresholds(output)`, or
    None where the table does not apply (`table_applies`, `thresholds`)."""
    import numba

    from rasterizer.image.uint8_kernels import bytes_by_thresholds

    # Under NUMBA_DISABLE_JIT the kernel is a Python loop per value: the
    # chain's NumPy passes are faster then.
    if not table_applies(output) or numba.config.DISABLE_JIT:
        return None
    key = (float(output.exposure), output.tone, output.encoding, float(output.gamma))
    table, found = _thresholds(*key), _buckets(*key)
    if table is None or found is None:
        return None
    rgb = np.ascontiguousarray(rgb_linear, dtype=np.float64)
    from rasterizer import frame_buffers

    out = frame_buffers.empty(rgb.shape, np.uint8)  # every value is written
    nan_byte = _nan_byte(*key)
    buckets, base, shift = found
    values = rgb.reshape(-1)
    if _use_kernel[0]:
        bytes_by_thresholds(values, values.view(np.int64), table, buckets, base, shift, nan_byte, out.reshape(-1))
    else:
        _bytes_by_search(values, table, nan_byte, out.reshape(-1))
    return out


__all__ = ["LEVELS", "display_bytes", "reference_bytes", "table_applies", "thresholds", "use_kernel"]
