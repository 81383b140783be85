"""Numba compiles per test module: how many kernels each module compiles and how long they take.

    python -m benchmarks.compile_counts [pytest arguments]

runs pytest in this process with a plugin that listens to Numba's compile
events and charges each top-level compile (a kernel called from Python, with
the callees it compiles) to the test module running at the time. Loading a
kernel from the on-disk cache is not a compile and is not counted, so run it
with an empty cache to see what a fresh install pays:

    NUMBA_CACHE_DIR=$(mktemp -d) python -m benchmarks.compile_counts -q -p no:cacheprovider

It prints one row per module (compiles, seconds, the slowest kernels) and the
totals, after pytest's own report.
"""

from __future__ import annotations

import sys
import time
from collections import Counter, defaultdict


class CompileRecorder:
    """A pytest plugin recording Numba's top-level compiles per test module."""

    def __init__(self) -> None:
        self.module = "(collection)"
        self.counts: Counter = Counter()
        self.seconds: dict[str, float] = defaultdict(float)
        self.kernels: dict[str, Counter] = defaultdict(Counter)
        self._starts: list[float] = []

    # --- Numba's event listener protocol ---
    def on_start(self, event) -> None:
        self._starts.append(time.perf_counter())

    def on_end(self, event) -> None:
        elapsed = time.perf_counter() - self._starts.pop()
        if self._starts:
            return  # a callee compiled inside another kernel's compile: charged to the caller
        fn = event.data["dispatcher"].py_func
        name = f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__name__}"
        self.counts[self.module] += 1
        self.seconds[self.module] += elapsed
        self.kernels[self.module][name] += elapsed

    # --- pytest hooks ---
    def pytest_runtest_setup(self, item) -> None:
        self.module = item.nodeid.split("::", 1)[0]

    def pytest_terminal_summary(self, terminalreporter) -> None:
        write = terminalreporter.write_line
        write("")
        write("Numba compiles per test module (top-level kernels, empty cache needed to see them all)")
        write(f"{'module':44s} {'compiles':>8s} {'seconds':>8s}  slowest kernels")
        for module in sorted(self.seconds, key=lambda m: -self.seconds[m]):
            slowest = ", ".join(f"{k} {s:.1f}s" for k, s in self.kernels[module].most_common(3))
            write(f"{module:44s} {self.counts[module]:8d} {self.seconds[module]:8.1f}  {slowest}")
        total = sum(self.seconds.values())
        write(f"{'total':44s} {sum(self.counts.values()):8d} {total:8.1f}")


def main(argv: list[str]) -> int:
    import numba.core.event as numba_event
    import pytest

    recorder = CompileRecorder()

    class _Listener(numba_event.Listener):
        def on_start(self, event):
            recorder.on_start(event)

        def on_end(self, event):
            recorder.on_end(event)

    listener = _Listener()
    numba_event.register("numba:compile", listener)
    try:
        return int(pytest.main(argv, plugins=[recorder]))
    finally:
        numba_event.unregister("numba:compile", listener)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
