"""User text in messages: quoted short and escaped.

Scene keys, names, OBJ lines and override paths come from files that can be
megabytes long and can hold terminal escapes, so a message never repeats
them whole: it quotes an `excerpt`, at most QUOTE_CHARS characters, escaped
as Python's repr escapes them. Standard library only: the command line's
`-D` overrides use it before anything heavy is imported.
"""

from __future__ import annotations

#: Characters of a bad line, token, key or name a message may quote.
QUOTE_CHARS = 40


def excerpt(text: str) -> str:
    """`text` quoted for a message: escaped (repr) and cut to QUOTE_CHARS characters."""
    text = str(text)
    if len(text) > QUOTE_CHARS:
        return repr(text[:QUOTE_CHARS]) + f"... ({len(text)} characters)"
    return repr(text)


def safe_repr(value: object) -> str:
    """repr(value), or a description when it has none (an int of more than
    4300 digits, a container that nests too deep, a repr that raises)."""
    try:
        return repr(value)
    except ValueError:
        if isinstance(value, int):
            return f"an integer of {value.bit_length()} bits"
        return f"a {type(value).__name__}"
    except Exception:  # RecursionError, or a repr that fails
        return f"a {type(value).__name__}"


__all__ = ["QUOTE_CHARS", "excerpt", "safe_repr"]
