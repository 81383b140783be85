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

Wavefront files declare no encoding. `read_lines` reads UTF-8 with or
without a byte order mark, UTF-16 LE and BE (with a BOM, or without one when
the first block's NUL bytes show the pattern of UTF-16 text) and UTF-32 with
a BOM; any other line that is not UTF-8 is read as Latin-1 (names in
g/usemtl/newmtl often are). UTF-16 and UTF-32 are decoded block by block and
handed on as UTF-8, so the line limit counts UTF-8 bytes and memory stays
bounded by the block size.

The readers are lenient by default (docs/scene-format.md, "Reading OBJ and
MTL files"): a line they cannot use is skipped and counted by kind in a
`Tally`, which words one warning per kind (`Problem`); in strict mode the
same lines are errors.
"""

from __future__ import annotations

import codecs
import re
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import Iterable, Iterator

from rasterizer.quoting import QUOTE_CHARS, excerpt

#: The longest line (or backslash-continued statement) an OBJ or MTL file
#: may have, in bytes; no real statement comes near it (a face of
#: MAX_FACE_CORNERS corners with full v/vt/vn indices is ~ 0.5 MiB).
MAX_LINE_BYTES = 1 << 20
#: The keyword `statements` gives a statement over MAX_LINE_BYTES (no real
#: keyword holds a space); its arguments are the error message and the
#: keyword the statement starts with ("" if none shows in its first
#: QUOTE_CHARS characters), so a lenient reader can keep its place (a
#: vertex's slot).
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
    return split_lines(as_utf8(blocks))


#: Byte order marks, longest first (the UTF-32 LE mark begins with UTF-16 LE's).
_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32-le"),
    (codecs.BOM_UTF32_BE, "utf-32-be"),
    (codecs.BOM_UTF8, "utf-8"),
    (codecs.BOM_UTF16_LE, "utf-16-le"),
    (codecs.BOM_UTF16_BE, "utf-16-be"),
)
#: Bytes of the first block looked at for UTF-16 without a BOM.
_SNIFF = 4096


def sniff_encoding(head: bytes) -> tuple[str | None, int]:
    """(codec, length of its byte order mark) of a file starting with `head`:
    a BOM names it; else UTF-16 LE (BE) when at least half the 2-byte units
    of the first _SNIFF bytes have a NUL high (low) byte and at most one in
    20 the other one (ASCII text in UTF-16: every unit; a binary or UTF-8
    file has NULs on both sides or none); else (None, 0): UTF-8, or Latin-1
    line by line."""
    for bom, codec in _BOMS:
        if head.startswith(bom):
            return codec, len(bom)
    sample = head[: min(len(head), _SNIFF) // 2 * 2]
    units = len(sample) // 2
    if units >= 2:
        low, high = sample[0::2].count(0), sample[1::2].count(0)
        if 2 * high >= units and 20 * low <= units:
            return "utf-16-le", 0
        if 2 * low >= units and 20 * high <= units:
            return "utf-16-be", 0
    return None, 0


def as_utf8(blocks: Iterable[bytes]) -> Iterator[bytes]:
    """The blocks of a file with a UTF-8 BOM dropped and UTF-16 or UTF-32
    (`sniff_encoding`) decoded block by block (undecodable units become
    U+FFFD) and encoded as UTF-8; other files as they are."""
    blocks = iter(blocks)
    first = b""
    for block in blocks:  # files come in 1 MiB blocks; a short first one is joined to the next ones
        first += block
        if len(first) >= _SNIFF:
            break
    if not first:
        return
    codec, bom = sniff_encoding(first)
    if codec is None:
        yield first
        yield from blocks
        return
    if codec == "utf-8":
        if first[bom:]:
            yield first[bom:]
        yield from blocks
        return
    decoder = codecs.getincrementaldecoder(codec)(errors="replace")
    for block in chain((first[bom:],), blocks):
        text = decoder.decode(block)
        if text:
            yield text.encode("utf-8")
    text = decoder.decode(b"", final=True)
    if text:
        yield text.encode("utf-8")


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

    `source` is text (a leading BOM dropped), or lists of lines as
    `read_lines` gives them. A statement over MAX_LINE_BYTES (characters,
    for text) comes as keyword OVERLONG with the error message and the
    statement's keyword as its arguments."""
    if isinstance(source, str):
        lines: Iterator = iter(source.removeprefix("\ufeff").splitlines())
    else:
        lines = chain.from_iterable(source)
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
                f"({MAX_LINE_BYTES / (1 << 20):g} MiB) for a line or statement; it starts {excerpt(over.head)}...",
                _keyword(over.head),
            ]
            continue
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        yield start, tokens[0], tokens[1:]


def _keyword(head: str) -> str:
    """The keyword a statement starting with `head` has, or "" when `head`
    shows none whole (a comment, or one token running to its end)."""
    body = head.split("#", 1)[0].lstrip()
    token = body.split(None, 1)
    return token[0] if token and len(body) > len(token[0]) else ""


# ---------------------------------------------------------------------------
# Lenient reading: what was skipped, counted by kind, one warning each


@dataclass(frozen=True)
class Problem:
    """One kind of line a lenient reader skips (or keeps in part), as its
    warning words it: "{source}: {verb} {count} {one|many}[: names] (first
    at line L)[; note]"."""

    one: str  # the noun for one line: "face with fewer than 3 vertices"
    many: str  # and for several: "faces with fewer than 3 vertices"
    note: str = ""  # what it means for the render, after "; "
    error: bool = True  # an error in strict mode (False: skipped in both modes, with the warning)
    verb: str = "skipped"  # what the reader did with the lines (the line count of a file counts "skipped" only)


#: Names (keywords) a warning lists before "...".
NAMES_SHOWN = 5


class Tally:
    """The lines a reader skipped or used in part, by `Problem` kind: how
    many, the first line and the first few names (keywords)."""

    __slots__ = ("counts",)

    def __init__(self) -> None:
        self.counts: dict[str, list] = {}  # kind -> [count, first line, names]

    def add(self, kind: str, lineno: int, name: str | None = None) -> None:
        entry = self.counts.get(kind)
        if entry is None:
            entry = self.counts[kind] = [0, lineno, []]
        entry[0] += 1
        if lineno < entry[1]:
            entry[1] = lineno
        if name is not None and name not in entry[2] and len(entry[2]) <= NAMES_SHOWN:
            entry[2].append(name)

    def __bool__(self) -> bool:
        return bool(self.counts)

    def skips(self, kinds: dict[str, Problem]) -> tuple["Skip", ...]:
        """One `Skip` per kind seen, in the order of their first lines."""
        out = [Skip(kinds[k], count, first, tuple(names)) for k, (count, first, names) in self.counts.items()]
        return tuple(sorted(out, key=lambda s: s.first_line))


@dataclass(frozen=True)
class Skip:
    """The lines of one `Problem` kind in one file."""

    problem: Problem
    count: int
    first_line: int
    names: tuple[str, ...] = ()

    @property
    def what(self) -> str:
        """`3 faces with fewer than 3 vertices`."""
        return f"{self.count} {self.problem.one if self.count == 1 else self.problem.many}"

    def warning(self, source: str) -> str:
        names = ""
        if self.names:
            names = ": " + ", ".join(self.names[:NAMES_SHOWN]) + (", ..." if len(self.names) > NAMES_SHOWN else "")
        at = f"first at line {self.first_line}" if self.count > 1 else f"at line {self.first_line}"
        note = f"; {self.problem.note}" if self.problem.note else ""
        return f"{source}: {self.problem.verb} {self.what}{names} ({at}){note}"
