"""Shared measurement helpers: medians over repeated runs, machine facts.

Speed claims in this project are ratios measured side by side in one run,
as medians after warm-up (never as timed tests).
"""

from __future__ import annotations

import os
import platform
import statistics
import time


def median_seconds(fn, repeats: int = 5, warmup: int = 1) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def machine_line() -> str:
    import numba
    import numpy

    threads = numba.get_num_threads()
    return (
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"NumPy {numpy.__version__}, Numba {numba.__version__}, {threads} Numba threads"
    )


def markdown_table(header: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(v) for v in r) + " |")
    return "\n".join(out)
