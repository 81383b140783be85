"""The statement syntax shared by Wavefront OBJ and MTL files, read line by line.

A file is read in blocks (`read_lines`), never whole, and split into lines
as `str.splitlines` splits text (`\\n`, `\\r\\n`, `\\r`, and the rarer
separators it knows), so memory stays bounded by the block size and
MAX_LINE_BYTES whatever the file holds: a line (up to `\\n`, `\\r\\n` or
`\\r`) longer than MAX_LINE_BYTES is read past, not kept, and
`statements` reports it as an OVERLONG statement,
which the readers turn into an error naming the line (with its length, the
limit and a short excerpt of its start). A statement continued over several
lines by trailing backslashes is held to the same limit.

Wavefront files declare no encoding and names in g/usemtl/newmtl may be
Latin-1: a line that is not UTF-8 is read as Latin-1.
"""

from __future__ import annotations

import re
from itertools import chain
from pathlib import Path
from typing import Iterable, Iterator

from rasterizer.quoting import QUOTE_CHARS, excerpt

#: The longest line (or backslash-continued statement) an OBJ or MTL file
#: may have, in bytes; no real statement comes near it (a face of
#: MAX_FACE_CORNERS corners with full v/vt/vn indices is ~ 0.5 MiB).
MAX_LINE_BYTES = 1 << 20
#: The keyword `statements` gives a statement over MAX_LINE_BYTES (no real
#: keyword holds a space); its one argument is the error message.
OVERLONG = "<statement too long>"
#: Bytes read from the file at a time.
_BLOCK = 1 << 20
#: The ASCII characters other than \n and \r at which `str.splitlines` ends a line.
_OTHER_SEPARATORS = re.compile("[\x0b\x0c\x1c-\x1e]")


class Overlong:
    """A line over the limit, read past without keeping it: its length in
    bytes, its first QUOTE_CHARS characters (for the message) and whether a
    trailing backslash continues it."""

    __slots__ = ("length", "head", "continued")

    def __init__(self, data: bytes | str):
        head = data[: 4 * QUOTE_CHARS]
        if isinstance(head, bytes):
            head = _decode(head)
        self.head = head[:QUOTE_CHARS]
        self.length = len(data) if isinstance(data, bytes) else len(data.encode("utf-8", "surrogatepass"))
        self.continued = data[-1:] in (b"\\", "\\")

    def extend(self, data: bytes) -> None:
        if data:
            self.length += len(data)
            self.continued = data[-1:] == b"\\"


def read_lines(path: str | Path, kind: str, digest=None, **kw) -> Iterator[list]:
    """The lines of an OBJ or MTL file (`kind` names it in messages) in lists,
    block by block: each a `str`, or an `Overlong` for a line over
    MAX_LINE_BYTES. `digest` (a hashlib object), if given, is updated with
    every byte read.

    Missing file: FileNotFoundError (the CLI's exit 66), raised here, before
    the first line; a directory, a device, a FIFO, a file over the size limit
    or an unreadable file: SceneError (`scene.files.read_blocks`)."""
    from rasterizer.scene.files import read_blocks

    blocks = read_blocks(Path(path), kind, _BLOCK, **kw)
    if digest is not None:
        blocks = _hashed(blocks, digest)
    return split_lines(blocks)


def _hashed(blocks: Iterable[bytes], digest) -> Iterator[bytes]:
    for block in blocks:
        digest.update(block)
        yield block


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _first_end(data: bytes) -> int:
    """Index of the first \\n or \\r in `data`, or -1."""
    n, r = data.find(b"\n"), data.find(b"\r")
    return n if r < 0 else r if n < 0 else min(n, r)


def _last_end(data: bytes) -> int:
    """Index of the last \\n or \\r in `data` that surely ends a line, or -1: a
    final \\r may be the first half of a \\r\\n split between two blocks."""
    stop = len(data) - 1 if data.endswith(b"\r") else len(data)
    return max(data.rfind(b"\n", 0, stop), data.rfind(b"\r", 0, stop))


def split_lines(blocks: Iterable[bytes], limit: int | None = None) -> Iterator[list]:
    """Lists of the lines in a stream of byte blocks, as `read_lines` gives them.

    A line's end is looked for with `bytes.find` (memchr), so the bytes of a
    line are scanned once however the blocks cut it; a line over `limit`
    bytes (default MAX_LINE_BYTES) is kept only as an `Overlong` while the
    rest of it is skipped."""
    limit = MAX_LINE_BYTES if limit is None else limit
    carry = b""  # the start of a line whose end has not been read yet (at most `limit` bytes)
    skip: Overlong | None = None  # the line over the limit being read past
    drop_lf = False  # the skipped line ended in a \r at the end of a block: a \n may follow
    for block in blocks:
        if drop_lf:
            drop_lf = False
            if block.startswith(b"\n"):
                block = block[1:]
        if skip is not None:
            end = _first_end(block)
            if end < 0:
                skip.extend(block)
                continue
            skip.extend(block[:end])
            yield [skip]
            skip = None
            if block[end] == 13:  # \r, maybe of \r\n
                if end + 1 == len(block):
                    drop_lf = True
                elif block[end + 1] == 10:
                    end += 1
            block = block[end + 1 :]
            if not block:
                continue
        data = carry + block if carry else block
        cut = _last_end(data)
        if cut >= 0:
            yield _lines(data[: cut + 1], limit)
        carry = data[cut + 1 :]
        ended = carry.endswith(b"\r")  # at a \r, or the \r of a \r\n
        if len(carry) - ended > limit:  # a line start already over the limit
            if ended:
                yield [Overlong(carry[:-1])]
                drop_lf = True
            else:
                skip = Overlong(carry)
            carry = b""
    if skip is not None:
        yield [skip]
    elif carry:
        yield _lines(carry, limit)


def _lines(data: bytes, limit: int) -> list:
    """The lines of `data` (whole lines, the last one's end included or at the end of the file)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    if text is not None and text.isascii() and not _OTHER_SEPARATORS.search(text):
        # One character per byte, and splitlines ends lines only at \n and \r
        # here: its lines' lengths are the byte counts the limit is about.
        lines = text.splitlines()
        if lines and max(map(len, lines)) > limit:
            lines = [Overlong(line) if len(line) > limit else line for line in lines]
        return lines
    # Line by line: a line that is not UTF-8 is Latin-1, and lengths are counted in bytes.
    out: list = []
    for raw in data.splitlines(keepends=True):
        body = raw.rstrip(b"\r\n") if raw.endswith((b"\n", b"\r")) else raw
        if len(body) > limit:
            out.append(Overlong(body))
        else:
            out.extend(_decode(raw).splitlines())
    return out


def statements(source: str | Iterable[list]) -> Iterator[tuple[int, str, list[str]]]:
    """(line number, keyword, arguments) of each statement, comments and
    blank lines skipped; a trailing backslash continues a statement on the
    next line (OBJ spec), reported at the line it starts on.

    `source` is text, or lists of lines as `read_lines` gives them. A
    statement over MAX_LINE_BYTES (characters, for text) comes as keyword
    OVERLONG with the error message as its one argument."""
    lines: Iterator = iter(source.splitlines()) if isinstance(source, str) else chain.from_iterable(source)
    lineno = 0
    for line in lines:
        lineno += 1
        start = lineno
        over = line if line.__class__ is Overlong else Overlong(line) if len(line) > MAX_LINE_BYTES else None
        if over is None and line.endswith("\\"):
            parts, size = [], 0
            while over is None and line.endswith("\\"):
                following = next(lines, None)
                if following is None:
                    break  # a backslash on the last line stays part of it
                lineno += 1
                parts.append(line[:-1])
                size += len(line)
                line = following
                if line.__class__ is Overlong or size + len(line) > MAX_LINE_BYTES:
                    over = Overlong(" ".join(parts))
                    over.length += 1 + (line.length if line.__class__ is Overlong else len(line))
                    over.continued = line.continued if line.__class__ is Overlong else line.endswith("\\")
            if over is None:
                line = " ".join(parts + [line])
        if over is not None:
            while over.continued:  # the rest of the statement: read past it too
                following = next(lines, None)
                if following is None:
                    break
                lineno += 1
                if following.__class__ is Overlong:
                    over.length += 1 + following.length
                    over.continued = following.continued
                else:
                    over.length += 1 + len(following)
                    over.continued = following.endswith("\\")
            what = "line" if lineno == start else f"statement (lines {start}-{lineno})"
            yield start, OVERLONG, [
                f"{what} of {over.length} bytes, over the limit of {MAX_LINE_BYTES} bytes "
                f"({MAX_LINE_BYTES / (1 << 20):g} MiB) for a line or statement; it starts {excerpt(over.head)}..."
            ]
            continue
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        yield start, tokens[0], tokens[1:]
