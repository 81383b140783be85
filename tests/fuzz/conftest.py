"""The fuzz tests attach the cases they ran to their reports (summed by tests/fuzz/tally.py)."""

from __future__ import annotations

import pytest

from tests.fuzz import counter


@pytest.fixture(autouse=True)
def fuzz_tally(request):
    """Attach the cases this test ran to its report."""
    before_cases, before_outcomes = counter.CASES.copy(), counter.OUTCOMES.copy()
    yield
    cases, outcomes = counter.CASES - before_cases, counter.OUTCOMES - before_outcomes
    request.node.user_properties.append(("fuzz", (dict(cases), dict(outcomes))))
