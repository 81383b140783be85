"""Runs at one and at two Numba threads, for the checks that a result has the same bytes at any thread count."""

from __future__ import annotations

import numba


def at_one_and_two_threads(run) -> list:
    """[run() at 1 Numba thread, run() at 2 (or as many as Numba has)]; the thread count is restored after."""
    before = numba.get_num_threads()
    results = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            results.append(run())
    finally:
        numba.set_num_threads(before)
    return results


def image_bytes(result) -> tuple[bytes, bytes]:
    """A render's linear colour and its 8-bit pixels, as bytes."""
    return result.rgb.tobytes(), result.to_uint8().tobytes()
