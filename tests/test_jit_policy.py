"""The jit decorator's compile policy (`rasterizer.jit`): a kernel called from
another kernel compiles once per argument types, never once more for a
literal constant or a parallel loop's unsigned index; and processes sharing
compiles (`share_compiles`) compile each function once between them."""

import os
import subprocess
import sys
import textwrap
import time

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


_SHARED_KERNELS = '''
from rasterizer.jit import jit


@jit
def leaf(x):
    return x * 0.5 + 1.0


@jit
def kernel(values):
    total = 0.0
    for k in range(values.shape[0]):
{body}
    return total
'''

_SHARED_CHILD = r'''
import sys, time
from pathlib import Path
import numpy as np
import numba.core.event as ev
from rasterizer import jit

compiled = []


class Count(ev.Listener):
    def on_start(self, event):
        """Counted at the end."""

    def on_end(self, event):
        compiled.append(event.data["dispatcher"].py_func.__name__)


ev.register("numba:compile", Count())
if sys.argv[1] == "shared":
    jit.share_compiles(Path(sys.argv[2]))
go = Path(sys.argv[3])
while not go.exists():  # both children start compiling at the same moment
    time.sleep(0.005)
import shared_kernels

print(shared_kernels.kernel(np.arange(5.0)), sorted(compiled))
'''


def _compile_in_two_processes(tmp_path, mode):
    """Two processes on one empty Numba cache, released at the same moment,
    each calling a kernel (with a callee) that takes a second or so to compile:
    the functions each one compiled and the kernel's value."""
    body = "\n".join(f"        total += leaf(values[k] + {i}.0) * {i + 1}.0" for i in range(120))
    (tmp_path / "shared_kernels.py").write_text(_SHARED_KERNELS.replace("{body}", body))
    (tmp_path / "locks").mkdir()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    go = tmp_path / "go"
    children = [subprocess.Popen([sys.executable, "-c", textwrap.dedent(_SHARED_CHILD), mode,
                                  str(tmp_path / "locks"), str(go)], env=env, cwd=tmp_path,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    time.sleep(1.5)  # both imported NumPy, Numba and the project, and are waiting
    go.touch()
    outs = []
    for child in children:
        out, err = child.communicate(timeout=300)
        assert child.returncode == 0, err
        outs.append(out.strip())
    return outs


def test_processes_sharing_compiles_compile_each_function_once_between_them(tmp_path):
    """`jit.share_compiles`: of two processes that need the same kernel at once
    on an empty cache, one compiles it (and its callee), the other waits and
    loads it from the cache; both compute the same value. (Without the locks,
    mode "alone", both compile both functions.)"""
    outs = _compile_in_two_processes(tmp_path, "shared")
    assert len({line.split(" ", 1)[0] for line in outs}) == 1, outs
    compiled = sorted(line.split(" ", 1)[1] for line in outs)
    assert compiled == ["['kernel', 'leaf']", "[]"], compiled
