"""The statement syntax shared by Wavefront OBJ and MTL files."""

from __future__ import annotations

from typing import Iterator


def statements(text: str) -> Iterator[tuple[int, str, list[str]]]:
    """(line number, keyword, arguments) of each statement, comments and
    blank lines skipped; a trailing backslash continues a statement on the
    next line (OBJ spec), reported at the line it starts on."""
    lines = text.splitlines()
    lineno = 0
    while lineno < len(lines):
        start = lineno + 1
        line = lines[lineno]
        lineno += 1
        while line.endswith("\\") and lineno < len(lines):
            line = line[:-1] + " " + lines[lineno]
            lineno += 1
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        yield start, tokens[0], tokens[1:]
