"""Reproduce the open bug of issue 20: a signal while Numba compiles on a cold cache.

Not collected by pytest (not a test_*.py file): it is a reproducer to run by
hand, as the bug shows about once in a few tries only, and a test that fails
that way would make every CI run a lottery. Each try starts `rasterizer
render` of the interruption tests' slow scene (or `rasterizer warmup`) on an
empty Numba cache of its own, waits until it is compiling, waits a little
more, sends the signal, and records the exit code; the expected outcome is
128 + the signal number with the one line "rasterizer: interrupted by ...".

    python -m tests.repro_signal_mid_compile --tries 20 [--signal TERM] [--after 1.5] [--warmup]

Seen on 2026-12-22 in a clean-clone CI run (2 pytest-xdist workers, cold
cache): SIGTERM 1.5 s after the compile notice ended in -11 (SIGSEGV) after
the line was printed, with PYTHONFAULTHANDLER=1 and no faulthandler output.
Not seen in 36 cold tries by hand the same day.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.test_interruptions import _SLOW_SCENE


def _compiling(work: Path) -> bool:
    """The render said it is compiling (a second of kernel loading without a cache hit)."""
    return "compiling kernels" in (work / "stderr.txt").read_text()


def _cached_one(work: Path) -> bool:
    """The first kernel is compiled and cached: the compiler is at work on the next ones."""
    return any((work / "numba-cache").rglob("*.nbi"))


def signal_mid_compile(work: Path, argv: list[str], signum: int, after_ready_s: float, ready=_compiling):
    """Run `rasterizer ARGV` in `work` on an empty Numba cache, wait until
    `ready(work)`, then `after_ready_s` more, and send `signum`. Returns
    (exit code, stderr lines, seconds from the signal to the exit)."""
    err_path = work / "stderr.txt"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(work / "numba-cache"), "PYTHONFAULTHANDLER": "1"}
    with open(err_path, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "rasterizer", *argv], cwd=work, env=env,
                                stdout=subprocess.DEVNULL, stderr=err)
        try:
            deadline = time.monotonic() + 120
            while not ready(work):
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("not compiling: " + err_path.read_text()[-2000:])
                time.sleep(0.05)
            time.sleep(after_ready_s)
            sent = time.monotonic()
            proc.send_signal(signum)
            proc.wait(timeout=60)
            answered = time.monotonic() - sent
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return proc.returncode, err_path.read_text().strip().splitlines(), answered


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tries", type=int, default=10)
    parser.add_argument("--signal", default="TERM", choices=["INT", "TERM", "HUP"])
    parser.add_argument("--after", type=float, default=1.5, help="seconds after the process is compiling")
    parser.add_argument("--warmup", action="store_true", help="signal `rasterizer warmup` instead of a render")
    args = parser.parse_args()
    signum = getattr(signal, "SIG" + args.signal)
    bad = 0
    for i in range(args.tries):
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            (work / "slow.toml").write_text(_SLOW_SCENE)
            argv, ready = (["warmup"], _cached_one) if args.warmup else (["render", "slow.toml", "-o", "out.png", "--first-run", "compile"],
                                                                         _compiling)
            code, lines, answered = signal_mid_compile(work, argv, signum, args.after, ready)
        ok = code == 128 + signum and lines and lines[-1].startswith("rasterizer: interrupted by")
        bad += not ok
        print(f"try {i + 1}: exit {code} in {answered:.2f} s{'' if ok else '  <-- ' + ' | '.join(lines[-3:])}")
    print(f"{bad} of {args.tries} tries did not exit cleanly")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
