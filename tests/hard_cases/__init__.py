"""The hard-case catalogue: named numerically hard inputs with exact expectations.

`catalogue.py` holds the cases as data (`python -m tests.hard_cases.catalogue
--markdown` prints docs/hard-cases.md), `runner.py` the helpers that feed them
to every visibility path and backend, `test_hard_cases.py` runs them, and
`precision.py` measures what each stage would lose in float32.
"""
