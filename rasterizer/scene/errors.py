"""Scene errors: one exception carrying every problem found, one per line.

Validation does not stop at the first problem; a scene author fixing a file
wants the whole list at once. `ErrorCollector` gathers the lines, each
prefixed with the source file and the key path, and raises one `SceneError`.
"""

from __future__ import annotations

import re
from typing import Iterable, Sequence

from rasterizer.quoting import excerpt, safe_repr

PathPart = str | int | object

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
#: Keys up to this long appear whole in key paths; longer ones (no key or
#: name anyone types) as an `excerpt`.
KEY_CHARS = 64


class SceneError(Exception):
    """Every problem in a scene, one message line each.

    `errors` is the list of lines; `str(err)` joins them with newlines so a
    CLI can print it as is.
    """

    def __init__(self, errors: str | Iterable[str]):
        if isinstance(errors, str):
            lines = [errors]
        else:
            lines = [str(line) for line in errors]
        self.errors: list[str] = lines
        super().__init__("\n".join(lines))

    def __str__(self) -> str:
        return "\n".join(self.errors)


def format_key(key: object) -> str:
    """A key as it would be written in a TOML dotted key; an `excerpt` when
    it is longer than KEY_CHARS or holds unprintable characters (a newline
    would split the message's line, an escape sequence reach the terminal)."""
    if not isinstance(key, str):
        # Non-string keys only come from Python dicts; repr keeps them recognisable.
        text = safe_repr(key)
        return text if len(text) <= KEY_CHARS else excerpt(text)
    if len(key) > KEY_CHARS or not key.isprintable():
        return excerpt(key)
    if _BARE_KEY.match(key):
        return key
    escaped = key.replace("\\", "\\\\").replace('"', '\\"')
    return f'"{escaped}"'


def format_path(parts: Sequence[PathPart]) -> str:
    """("lights", 1, "color") -> "lights[1].color"."""
    out = ""
    for part in parts:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        else:
            key = format_key(part)
            out += f".{key}" if out else key
    return out


class ErrorCollector:
    """Collects `source: key.path: message` lines, then raises them together."""

    def __init__(self, source: str, *, limit: int | None = None):
        self.source = source
        self.limit = limit
        self.errors: list[str] = []
        self.dropped = 0

    def add(self, path: Sequence[PathPart], message: str) -> None:
        if self.limit is not None and len(self.errors) >= self.limit:
            self.dropped += 1
            return
        where = format_path(path)
        prefix = f"{self.source}: {where}: " if where else f"{self.source}: "
        self.errors.append(prefix + message)

    def add_line(self, line: str) -> None:
        """A line already formatted by the caller (e.g. `file:LINE: message`)."""
        if self.limit is not None and len(self.errors) >= self.limit:
            self.dropped += 1
            return
        self.errors.append(line)

    def __len__(self) -> int:
        return len(self.errors) + self.dropped

    def __bool__(self) -> bool:
        return len(self) > 0

    def error(self) -> SceneError:
        lines = list(self.errors)
        if self.dropped:
            lines.append(f"{self.source}: ... and {self.dropped} more errors")
        return SceneError(lines)

    def raise_if_any(self) -> None:
        if self:
            raise self.error()
