"""The jit decorator's typing policy (`rasterizer.jit`): a kernel called from
another kernel compiles once per argument types, never once more for a
literal constant or a parallel loop's unsigned index."""

import numba
import numpy as np

from rasterizer.jit import _typed_without_literals


def jit(fn=None, *, parallel=False):
    """`rasterizer.jit.jit`'s typing policy without its disk cache, so each
    test process compiles (a cached caller would load without typing its callees)."""
    def decorate(body):
        return _typed_without_literals(numba.njit(cache=False, parallel=parallel)(body))
    return decorate if fn is None else decorate(fn)


@jit
def _scaled(i, values):
    return values[i] * 2.0


@jit
def _calls_with_a_literal(values):
    total = 0.0
    count = 0  # a counter starts as a literal 0 before the loop widens it
    for k in range(values.shape[0]):
        total += _scaled(count, values)
        total += _scaled(0, values)
        count += 1
    return total


@jit(parallel=True)
def _calls_from_prange(values, out):
    for i in numba.prange(values.shape[0]):
        out[i] = _scaled(i, values)


def test_a_literal_argument_does_not_compile_a_second_copy():
    values = np.arange(4.0)
    # The value itself: k-th step adds values[k] * 2 and values[0] * 2.
    assert _calls_with_a_literal(values) == sum(2.0 * values[k] + 2.0 * values[0] for k in range(4))
    out = np.empty(4)
    _calls_from_prange(values, out)
    np.testing.assert_array_equal(out, values * 2.0)
    index_types = {sig[0] for sig in _scaled.signatures}
    assert index_types == {numba.types.int64}, _scaled.signatures
