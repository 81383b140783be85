"""The fuzzing suite's count, summed from the test reports and printed at the
end of the run; under the `ci` profile a full run of the suite must reach
`counter.FUZZ_MINIMUM` cases or the session fails.

Each fuzz test tallies its cases in its own process and attaches the tally
to its report (`user_properties`, tests/fuzz/conftest.py), so the count is
right with or without pytest-xdist: these hooks run where the summary is
printed (the controller under xdist), which loads only tests/conftest.py,
so that file imports them from here.
"""

from __future__ import annotations

import os
from collections import Counter

import pytest

from tests.fuzz import counter

_cases: Counter = Counter()
_outcomes: Counter = Counter()
_ran: set = set()
#: The hypothesis tests whose cases count toward the minimum: the minimum
#: applies to a run in which all of them passed.
HYPOTHESIS_TESTS = {
    "test_fuzzed_scenes_give_an_image_or_a_clean_error",
    "test_fuzzed_obj_and_mtl_files_give_an_image_or_a_clean_error",
    "test_fuzzed_mesh_arrays_give_an_image_or_a_clean_error",
}


def pytest_runtest_logreport(report):
    if report.when == "call" and report.passed and "tests/fuzz/" in report.nodeid:
        _ran.add(report.nodeid.split("::")[-1].split("[")[0])
    if report.when == "teardown":
        for name, value in report.user_properties:
            if name == "fuzz":
                _cases.update(value[0])
                _outcomes.update(value[1])


def _short_of_minimum() -> bool:
    full = HYPOTHESIS_TESTS <= _ran
    profile = os.environ.get("HYPOTHESIS_PROFILE", "ci")
    return full and profile == "ci" and sum(_cases.values()) < counter.FUZZ_MINIMUM


def pytest_terminal_summary(terminalreporter):
    if not _cases:
        return
    total = sum(_cases.values())
    parts = ", ".join(f"{kind} {n}" for kind, n in sorted(_cases.items()))
    outcomes = ", ".join(f"{k} {n}" for k, n in sorted(_outcomes.items()))
    terminalreporter.write_line(f"fuzz: {total} cases ({parts}); outcomes: {outcomes}")
    if _short_of_minimum():
        terminalreporter.write_line(f"fuzz: FAILED: the ci profile ran {total} cases, fewer than "
                                    f"{counter.FUZZ_MINIMUM}", red=True)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    if _short_of_minimum() and session.exitstatus == 0:
        session.exitstatus = 1
