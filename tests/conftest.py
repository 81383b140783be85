"""Hypothesis profiles and shared fixtures.

HYPOTHESIS_PROFILE selects the profile: `ci` (default, bounded so the whole
suite stays within CI's time), `dev` (a few examples, for quick edits) or
`thorough` (many examples, run on request:
`HYPOTHESIS_PROFILE=thorough pytest -m stability`).
Jitted paths compile on first use, so examples have no deadline.
"""

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# The fuzzing suite's count (tests/fuzz/tally.py): hooks of the process that prints the summary.
from tests.fuzz.tally import pytest_runtest_logreport, pytest_sessionfinish, pytest_terminal_summary  # noqa: F401

settings.register_profile("dev", max_examples=15, deadline=None)
settings.register_profile(
    "ci", max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# Every child process a test starts (the command line, a script, a notebook's
# kernel) imports this checkout, as the test process does (pytest puts the
# root first on sys.path). Without it a child started in another folder
# imports the installed copy instead: after an edit, older code than the test
# process runs; on a non-editable install (the README's test command), a copy
# with a Numba cache of its own, which the children compiled from cold while
# the session's warm-up had compiled the checkout's (about 90 kernels, a
# minute of CI's compiling).
CHECKOUT = Path(__file__).resolve().parents[1]
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(CHECKOUT), os.environ.get("PYTHONPATH")) if p)

# A command-line first run on a cold Numba cache starts a detached compiler
# (rasterizer.background_compile) that would outlive the session and load the
# machine under the tests; tests/test_first_run.py tests it with this set too.
os.environ.setdefault("RASTERIZER_BACKGROUND_COMPILE", "0")


@pytest.fixture(scope="session", autouse=True)
def warm_kernels():
    """Compile (or load) the Numba kernels once, before any timed example.

    In a run on several xdist workers (the README's test command), every
    worker warms every kernel, sharing the steps through lock files beside
    the cache (`warmup.warm_all(lock_dir=...)`): on a cold cache each kernel
    is compiled once, by one worker, instead of by whichever workers first
    need it at the same time. A run on one process warms only the default
    kernels and compiles the rest where a test needs them."""
    from rasterizer import warmup

    if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) > 1:
        from rasterizer import jit
        from rasterizer.background_compile import state_dir

        # For the whole session: the kernels only some tests compile (the
        # scalar `illuminate` and its twins) are compiled once too.
        jit.share_compiles(state_dir() / warmup.COMPILE_LOCKS)
        warmup.warm_all(lock_dir=state_dir())
    else:
        warmup.warm_up()


@pytest.fixture(scope="module")
def one_numba_thread():
    """Run the Numba kernels on one thread in the modules that ask for it: the results do not depend on
    the thread count (rows are split into bands with one writer each; see
    `test_thread_count_does_not_change_the_bits`), and on a shared, loaded
    machine waking a thread team costs milliseconds per call on tiny images."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)
