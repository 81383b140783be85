"""Try, many times over, issue 20's bug: a signal while Numba compiles on a cold cache.

Fixed since the command line compiles in a child process
(`rasterizer.background_compile.run`): the command stops the child and exits,
so no LLVM runs in the process that handles the signal. The suite's
tests/test_interruptions.py runs each case once; this runs them N times.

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
import signal
import sys
import tempfile
from pathlib import Path

from tests.test_interruptions import _SLOW_SCENE, _cached_one, _compiling, _signal_mid_compile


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
            code, lines, answered = _signal_mid_compile(work, argv, signum, args.after, ready)
        ok = code == 128 + signum and lines and lines[-1].startswith("rasterizer: interrupted by")
        bad += not ok
        print(f"try {i + 1}: exit {code} in {answered:.2f} s{'' if ok else '  <-- ' + ' | '.join(lines[-3:])}")
    print(f"{bad} of {args.tries} tries did not exit cleanly")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
