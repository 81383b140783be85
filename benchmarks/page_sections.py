"""Sections of docs/performance.md that their own benchmarks write.

`python -m benchmarks.performance` rewrites the page; the sections other
benchmarks own ("## Shadows" and "## Area-light shadows" by
`benchmarks.shadows`, "## First run" by `benchmarks.first_run`, "## Per-pixel
shading, term by term" by `benchmarks.shade_breakdown --write`, "## Compile
time per kernel set" by `benchmarks.compile_steps --write`) are carried
over as they were, and each of those benchmarks replaces only its own
section. "## The test suite, cold" is written by hand (from a clean-clone
`.ci/run`) and carried over the same way."""

from __future__ import annotations

from pathlib import Path

#: Headings of the sections other benchmarks write, in page order.
OWNED = ("## First run", "## Compile time per kernel set", "## Shadows", "## Area-light shadows",
         "## Per-pixel shading, term by term", "## The test suite, cold")


def section_of(page: str, heading: str) -> str | None:
    """The section under `heading` (up to the next "## " heading), or None."""
    start = page.find("\n" + heading + "\n")
    if start < 0:
        return None
    end = page.find("\n## ", start + 1)
    return page[start + 1:end if end >= 0 else len(page)]


def replace_section(path: Path, heading: str, text: str) -> None:
    """Replace the page's section under `heading` with `text` (which starts with the heading), or append it."""
    page = path.read_text() if path.exists() else ""
    start = page.find("\n" + heading + "\n")
    if start < 0:
        page = page.rstrip("\n") + "\n\n" + text
    else:
        nxt = page.find("\n## ", start + 1)
        page = page[:start + 1] + text + (page[nxt:] if nxt >= 0 else "")
    path.write_text(page.rstrip("\n") + "\n")
