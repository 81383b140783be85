"""The statement syntax shared by Wavefront OBJ and MTL files."""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

from rasterizer.scene.errors import SceneError


def read_text(path: str | Path, kind: str) -> str:
    """The text of an OBJ or MTL file (`kind` names it in messages).

    Missing file: FileNotFoundError (the CLI's exit 66); a directory, a
    device, a FIFO, a file over the size limit or an unreadable file:
    SceneError (`scene.files.read_input`). Wavefront files declare no encoding and
    names in g/usemtl/newmtl may be Latin-1, so that is the fallback."""
    from rasterizer.scene.files import read_input

    data = read_input(Path(path), kind)  # a regular file under the size limit (`scene.files`)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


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
