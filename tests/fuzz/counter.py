"""The fuzzing suite's tally in this process: cases run per kind and their outcomes."""

from __future__ import annotations

import os
from collections import Counter

#: Cases the `ci` profile must run in all (issue 20, item 7).
FUZZ_MINIMUM = 2000

CASES: Counter = Counter()
OUTCOMES: Counter = Counter()

#: Examples per hypothesis test, by profile: under `ci` the three add up to
#: over FUZZ_MINIMUM (the corpus adds its seeds).
EXAMPLES = {"dev": 30, "ci": 700, "thorough": 5000}


def examples() -> int:
    return EXAMPLES.get(os.environ.get("HYPOTHESIS_PROFILE", "ci"), EXAMPLES["ci"])


def record(kind: str, outcome: str) -> None:
    CASES[kind] += 1
    OUTCOMES[outcome] += 1
