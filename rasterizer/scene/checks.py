"""The machinery every scene section is checked with: leaf checkers, "got ..." text, error collection.

A `Validator` records each problem in its `ErrorCollector` and returns
`INVALID` in place of the value, so a section keeps checking after the first
mistake and one run reports the whole list. Each line reads
`source: key.path: expected ..., got ...`; unknown keys and enum values carry
a "did you mean". The checkers never trust the input's types: a string where
a table belongs, None, NumPy arrays, nested lists all end in a recorded error,
never in another exception.

Nor do they trust its sizes: a message quotes a string, key or name as an
`excerpt` (40 characters at most, escaped), and a "did you mean" is looked
for only for words of at most SUGGEST_MAX_CHARS characters among at most
SUGGEST_MAX_CANDIDATES names, and for the first SUGGEST_MAX_LOOKUPS
mistakes of a run: difflib's cost grows with the product of the lengths
compared (a 200 MB key would take minutes and gigabytes to get no
suggestion) and with the number of names.

Booleans are never numbers, even though Python says `True == 1`:
`width = true` is a mistake, not a 1.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from rasterizer.quoting import excerpt, safe_repr
from rasterizer.scene.errors import ErrorCollector

#: The longest word a "did you mean" is looked for (no key or name is longer).
SUGGEST_MAX_CHARS = 64
#: No "did you mean" among more names than this (a scene's own material names can be many).
SUGGEST_MAX_CANDIDATES = 1000
#: Mistakes per validation run that get a "did you mean" looked for; the rest are reported without.
SUGGEST_MAX_LOOKUPS = 200


class _Invalid:
    """Returned by a checker whose value was wrong (the error is already recorded)."""

    def __repr__(self) -> str:
        return "INVALID"


INVALID: Any = _Invalid()
#: A section or key the scene does not have (`d.get(key, MISSING)`), unlike one set to None.
MISSING: Any = object()


# ---------------------------------------------------------------------------
# Describing values for "got ..." and classifying them


def is_number(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def is_int(v: object) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def to_float(v: object) -> float:
    try:
        return float(v)  # type: ignore[arg-type]
    except OverflowError:
        # Only Python ints beyond float range get here; their sign survives.
        return math.inf if v > 0 else -math.inf  # type: ignore[operator]


def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fmt_num(x: object) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if is_int(x):
        try:
            return _short(str(int(x)))  # type: ignore[arg-type]
        except ValueError:  # beyond Python's int-to-str digit limit
            return f"an integer of {int(x).bit_length()} bits"  # type: ignore[arg-type]
    return repr(to_float(x))


def _fmt_bound(x: float | int) -> str:
    """Bounds in expectations print like a person writes them: 0, 180, 0.5."""
    f = float(x)
    return str(int(f)) if f.is_integer() else repr(f)


def fmt_vec(values: Sequence[Any]) -> str:
    return "[" + ", ".join(fmt_num(v) for v in values) + "]"


def describe(v: object) -> str:
    """A value as it appears after "got": short, and naming its type when that is the problem."""
    if v is None:
        return "None"
    if isinstance(v, (bool, np.bool_)):
        return f"a boolean ({'true' if v else 'false'})"
    if is_number(v):
        return fmt_num(v)
    if isinstance(v, str):
        return f"the string {excerpt(v)}"
    if isinstance(v, Mapping):
        return "a table"
    if isinstance(v, np.ndarray):
        if v.ndim == 1 and v.size <= 8 and v.dtype.kind in "iuf":
            return fmt_vec(v.tolist())
        return f"an array of shape {v.shape} and dtype {v.dtype}"
    if isinstance(v, (list, tuple)):
        if len(v) <= 8 and all(is_number(x) or isinstance(x, (bool, np.bool_)) for x in v):
            return fmt_vec(v)
        text = ""
        if len(v) <= 20:  # a longer list's repr is longer than 60 characters
            try:
                text = repr(v)
            except Exception:  # a pathological element; the length still helps
                pass
        if text and len(text) <= 60:
            return text
        return f"a list of {len(v)} items"
    return f"a {type(v).__name__}"


def did_you_mean(word: object, candidates: Sequence[str]) -> str | None:
    """The candidate `word` was probably meant to be (same letters in another
    case, else difflib's closest), or None; always None for a word longer
    than SUGGEST_MAX_CHARS or more than SUGGEST_MAX_CANDIDATES candidates."""
    if not isinstance(word, str) or not candidates or len(word) > SUGGEST_MAX_CHARS:
        return None
    if len(candidates) > SUGGEST_MAX_CANDIDATES:
        return None
    lowered = {c.lower(): c for c in candidates if isinstance(c, str) and len(c) <= SUGGEST_MAX_CHARS}
    if word.lower() in lowered:
        return lowered[word.lower()]
    matches = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[matches[0]] if matches else None


def one_of(choices: Sequence[str]) -> str:
    return "one of " + ", ".join(repr(c) for c in choices)


def as_row(v: object) -> list | None:
    """A 1-D sequence as a Python list, or None when it is not one."""
    if isinstance(v, (list, tuple)):
        return list(v)
    if isinstance(v, np.ndarray) and v.ndim == 1:
        return v.tolist()
    return None


# ---------------------------------------------------------------------------


class Validator:
    """One validation run: where errors and warnings go, and the checkers that record them.

    Every checker takes the value and its key path, and returns the checked
    value or INVALID (the error already recorded).
    """

    def __init__(self, source: str, base_dir: Path | None, allow_outside: bool = False):
        self.err = ErrorCollector(source)
        self.base_dir = base_dir  # where relative mesh file paths resolve; None: the current directory
        self.allow_outside = allow_outside  # may files outside the scene's tree be read (`scene.files`)
        self.obj_import = None  # obj_scene.ObjImport, made by the first `file` object
        self.warnings: list[str] = []  # effects the scene asks for that render differently
        self.lookups = 0  # "did you mean" lookups so far (`suggest`)
        self.memo: dict[str, Any] = {}  # values the sections compute once per run (the sorted material names)

    def suggest(self, word: object, candidates: Sequence[str]) -> str | None:
        """`did_you_mean`, for the first SUGGEST_MAX_LOOKUPS mistakes of this run."""
        self.lookups += 1
        return did_you_mean(word, candidates) if self.lookups <= SUGGEST_MAX_LOOKUPS else None

    def fail(self, path: tuple, expected: str, got: object, *, got_text: str | None = None) -> Any:
        self.err.add(path, f"expected {expected}, got {got_text if got_text is not None else describe(got)}")
        return INVALID

    def number(
        self,
        v: object,
        path: tuple,
        *,
        lo: float | int | None = None,
        hi: float | int | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        integer: bool = False,
        what: str | None = None,
    ) -> Any:
        if what is None:
            what = "an integer" if integer else "a number"
            if lo is not None and hi is not None:
                what += f" in {'(' if lo_open else '['}{_fmt_bound(lo)}, {_fmt_bound(hi)}{')' if hi_open else ']'}"
            elif lo is not None:
                what += f" {'>' if lo_open else '>='} {_fmt_bound(lo)}"
            elif hi is not None:
                what += f" {'<' if hi_open else '<='} {_fmt_bound(hi)}"
        if integer:
            if not is_int(v):
                return self.fail(path, what, v)
            x: float | int = int(v)  # type: ignore[arg-type]
        else:
            if not is_number(v):
                return self.fail(path, what, v)
            x = to_float(v)
            if not math.isfinite(x):
                return self.fail(path, what, v)
        if lo is not None and (x < lo or (lo_open and x == lo)):
            return self.fail(path, what, v)
        if hi is not None and (x > hi or (hi_open and x == hi)):
            return self.fail(path, what, v)
        return x

    def vec3(self, v: object, path: tuple, *, nonneg: bool = False, nonzero: bool = False) -> Any:
        what = "3 numbers >= 0" if nonneg else "3 numbers"
        row = as_row(v)
        if row is None:
            return self.fail(path, what, v)
        if len(row) != 3:
            if all(is_number(x) for x in row):
                return self.fail(path, what, v, got_text=str(len(row)))
            return self.fail(path, what, v)
        if not all(is_number(x) for x in row):
            return self.fail(path, what, v)
        out = tuple(to_float(x) for x in row)
        if not all(math.isfinite(x) for x in out) or (nonneg and any(x < 0 for x in out)):
            return self.fail(path, what, v, got_text=fmt_vec(row))
        if nonzero and not any(out):
            return self.fail(path, "a nonzero vector", v, got_text=fmt_vec(row))
        return out

    def enum(self, v: object, path: tuple, choices: Sequence[str]) -> Any:
        if isinstance(v, str) and v in choices:
            return v
        guess = self.suggest(v, choices)
        hint = f"; did you mean {guess!r}?" if guess is not None else ""
        got = excerpt(v) if isinstance(v, str) else describe(v)
        self.err.add(path, f"expected {one_of(choices)}, got {got}{hint}")
        return INVALID

    def boolean(self, v: object, path: tuple) -> Any:
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        return self.fail(path, "true or false", v)

    def string(self, v: object, path: tuple, what: str = "a string") -> Any:
        if isinstance(v, str):
            return v
        return self.fail(path, what, v)

    def unknown_key(self, path: tuple, candidates: Sequence[str], extra: str | None = None) -> None:
        key = path[-1]
        if not isinstance(key, str):
            # Only Python dicts have non-string keys; an int would print like a list index.
            path = path[:-1] + (safe_repr(key),)
        guess = self.suggest(key, candidates)
        if guess is not None:
            self.err.add(path, f"unknown key; did you mean {guess!r}?")
        elif extra is not None:
            self.err.add(path, f"unknown key; {extra}")
        else:
            self.err.add(path, f"unknown key; expected {one_of(candidates)}")

    def table(self, v: object, path: tuple, keys: Sequence[str] | None, what: str = "a table") -> Mapping | None:
        """The table itself, after reporting every key not in `keys` (None: any key)."""
        if not isinstance(v, Mapping):
            self.fail(path, what, v)
            return None
        if keys is not None:
            for key in v:
                if key not in keys:
                    self.unknown_key(path + (key,), keys)
        return v

    def array_of_tables(self, v: object, path: tuple, example: str) -> list:
        """The items of an array such as [[lights]] (MISSING: none); each item is the caller's to check."""
        if v is MISSING:
            return []
        if not isinstance(v, (list, tuple)):
            self.fail(path, f"an array of tables ({example})", v)
            return []
        return list(v)
