"""Key-path overrides of a scene dict: `-D lights[0].color=[1,0,0]`, a sweep's axes, an animation's frames.

`apply_override(d, "lights[0].color", value)` sets one value in a scene dict
before validation; `parse_value` reads a command-line value as TOML (else
text); `split_values` splits a sweep's `3,5,[0,1,2]` at its top-level
commas. Standard library only: the command line imports it before anything
heavy.
"""

from __future__ import annotations

import re
from typing import Any, Sequence

from rasterizer.quoting import excerpt


class OverrideError(Exception):
    """A -D override names a path that cannot be set in the scene dict."""


def parse_value(text: str) -> Any:
    """A -D value: TOML if it parses as one value, else the text itself.

    So `320` is an int, `[0,1,5]` a list, `true` a bool, `"x"` and `x` both
    the string x. Anything that would smuggle in further TOML keys (a
    newline) is taken literally rather than half-parsed.
    """
    import tomllib

    try:
        parsed = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text
    if set(parsed) != {"v"}:
        return text
    return parsed["v"]


# A key is bare (letters, digits, _ and -, as in TOML) or "quoted", followed
# by any number of [index] suffixes. Negative indices count from the end.
_SEGMENT = re.compile(r'(?:(?P<bare>[A-Za-z0-9_-]+)|"(?P<quoted>[^"]*)")(?P<idx>(?:\[\s*-?\d+\s*\])*)')
_INDEX = re.compile(r"\[\s*(-?\d+)\s*\]")


def parse_key_path(key_path: str) -> list[str | int]:
    """`lights[0].color` -> ["lights", 0, "color"]. Raises OverrideError."""
    steps: list[str | int] = []
    pos = 0
    text = key_path.strip()
    if not text:
        raise OverrideError("empty key path")
    while True:
        m = _SEGMENT.match(text, pos)
        if m is None or m.end() == pos:
            raise OverrideError(f"bad key path {excerpt(key_path)} (near character {pos + 1})")
        name = m.group("bare") if m.group("bare") is not None else m.group("quoted")
        steps.append(name)
        for index in _INDEX.findall(m.group("idx")):
            try:
                steps.append(int(index))
            except ValueError:  # more digits than int() converts (4300)
                raise OverrideError(f"bad key path {excerpt(key_path)}: index of {len(index)} digits") from None
        pos = m.end()
        if pos == len(text):
            return steps
        if text[pos] != ".":
            raise OverrideError(f"bad key path {excerpt(key_path)} (near character {pos + 1})")
        pos += 1


#: Names up to this long are shown whole in a key path, and paths up to
#: twice as long; longer ones as an `excerpt`.
_NAME_CHARS = 64


def _show(steps: Sequence[str | int]) -> str:
    """A key path for a message (only built when raising: a path of n steps costs n)."""
    parts = []
    for s in steps:
        if isinstance(s, int):
            parts.append(f"[{s}]")
        else:
            if len(s) > _NAME_CHARS or not s.isprintable():
                shown = excerpt(s)
            else:
                shown = s if re.fullmatch(r"[A-Za-z0-9_-]+", s) else f'"{s}"'
            parts.append(("." if parts else "") + shown)
    out = "".join(parts)
    return out if len(out) <= 2 * _NAME_CHARS else excerpt(out)


def apply_override(d: dict, key_path: str, value: Any) -> None:
    """Set `key_path` (e.g. `lights[0].color`) in the scene dict `d` to `value`.

    Missing tables along the way are created; list indices must already
    exist (an override edits a list, it does not invent its other entries).
    Raises OverrideError naming the offending part of the path.
    """
    steps = parse_key_path(key_path)
    created: list[tuple[dict, str]] = []
    try:
        _set_path(d, steps, value, created)
    except OverrideError:
        # A failed override leaves the dict as it was, not half-extended.
        for parent, key in reversed(created):
            parent.pop(key, None)
        raise


def _set_path(d: dict, steps: list[str | int], value: Any, created: list[tuple[dict, str]]) -> None:
    node: Any = d
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        if isinstance(step, int):
            if not isinstance(node, list):
                raise OverrideError(f"{_show(steps[: i + 1])}: '{_show(steps[:i])}' is not a list")
            if not -len(node) <= step < len(node):
                n = len(node)
                raise OverrideError(
                    f"{_show(steps[: i + 1])}: index {step} out of range "
                    f"('{_show(steps[:i])}' has {n} entr{'y' if n == 1 else 'ies'})"
                )
            if last:
                node[step] = value
                return
            node = node[step]
        else:
            if not isinstance(node, dict):
                raise OverrideError(f"{_show(steps[: i + 1])}: '{_show(steps[:i])}' is not a table")
            if last:
                node[step] = value
                return
            nxt = steps[i + 1]
            if step not in node:
                if isinstance(nxt, int):
                    raise OverrideError(
                        f"{_show(steps[: i + 2])}: index {nxt} out of range ('{_show(steps[: i + 1])}' does not exist)"
                    )
                node[step] = {}
                created.append((node, step))
            node = node[step]


def split_values(text: str) -> list[str]:
    """A sweep axis's values: `3,5,10` -> ["3", "5", "10"], split only at
    commas outside brackets, braces and quotes, so `[0,1,5],[1,1,5]` is two
    values. Raises OverrideError for unbalanced brackets or an empty value."""
    parts: list[str] = []
    depth = 0
    quote = ""
    current = ""
    for ch in text:
        if quote:
            current += ch
            if ch == quote:
                quote = ""
            continue
        if ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise OverrideError(f"unbalanced '{ch}' in {excerpt(text)}")
        elif ch == "," and depth == 0:
            parts.append(current.strip())
            current = ""
            continue
        current += ch
    if depth != 0 or quote:
        raise OverrideError(f"unclosed {'quote' if quote else 'bracket'} in {excerpt(text)}")
    parts.append(current.strip())
    if any(not p for p in parts):
        raise OverrideError(f"empty value in {excerpt(text)}")
    return parts


__all__ = ["OverrideError", "apply_override", "parse_key_path", "parse_value", "split_values"]
