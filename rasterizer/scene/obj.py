"""Wavefront OBJ geometry: vertices, polygon faces, per-vertex normals if consistent.

Geometry and texture coordinates are read: `vt u [v [w]]` (w, a 3D texture's
third coordinate, is read past; a missing v is 0), kept per face corner
(`ObjData.corner_texcoords`, rows of `ObjData.texcoord_table`) because a
vertex on a texture seam has one coordinate per side; `scene.obj_mesh` splits
such vertices (docs/scene-format.md, "Textures"). Materials are recorded by
name per face (`usemtl`) without reading the .mtl file. Vertex colours (`v x y z r g
b`, MeshLab's, CloudCompare's and Blender's exporters) are kept
(`ObjData.colors`), linear RGB in 0..1 (`scene.vertex_colors`: a 0..255
file is scaled, with one warning, and the display colours decoded from
sRGB); they replace the material's diffuse colour (docs/scene-format.md,
"Vertex colours"). A file where only some `v` lines have colours is a
warning (strict: an error) and its colours are not used.

Lenient by default (docs/scene-format.md, "Reading OBJ and MTL files"): a
line that cannot be used is skipped and counted by kind (`PROBLEMS`), one
warning per kind in `ObjData.warnings` ("m.obj: skipped 12 faces with fewer
than 3 vertices (first at line 40)"). A vertex, normal or texture
coordinate with bad numbers keeps its place, so the indices after it still
mean what the file meant, and the faces using a skipped vertex are skipped
too. `l`, `p`, free-form curves and surfaces and `call` are skipped with a
warning in both modes; `mg`, `lod` and the other display attributes
silently. Smoothing groups (`s N`, `s off`, `s 0`) are kept per face
(`ObjData.face_smoothing`), and the normals of faces that give them per
corner (`ObjData.corner_normals`) even where a vertex has several:
`scene.obj_mesh` builds the mesh from them (docs/scene-format.md,
"Smoothing").

`strict=True` reads as the reader always did: every such line is an error
`path:LINE: message`, up to MAX_ERRORS bad lines collected before one
SceneError is raised. The file is read line by line
(`wavefront.read_lines`): a line over `wavefront.MAX_LINE_BYTES` is a bad
line, not a MemoryError, and so is a face of more than
`geometry.triangulate.MAX_FACE_CORNERS` corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import accumulate, chain
from pathlib import Path
from typing import Iterable

import numpy as np

from rasterizer.geometry.triangulate import MAX_FACE_CORNERS
from rasterizer.scene.errors import SceneError
from rasterizer.scene.files import excerpt
from rasterizer.scene.wavefront import OVERLONG, MAX_LINE_BYTES, Problem, Skip, Tally, read_lines, statements

__all__ = ["ObjData", "read_obj", "parse_obj", "MAX_ERRORS", "PROBLEMS"]

MAX_ERRORS = 20

# Statements of the OBJ spec (and common extensions) that carry nothing this
# renderer draws: display and render attributes, skipped without complaint...
_QUIET = frozenset(
    {"mg", "maplib", "usemap", "lod", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj"}
)
# ... and geometry it does not draw, skipped with a warning (in both modes:
# they are standard OBJ, never errors).
_FREE_FORM = frozenset(
    {"vp", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end",
     "con", "ctech", "stech"}
)  # fmt: skip
_IGNORED = _QUIET | _FREE_FORM | {"l", "p", "call", "csh"}
#: `ObjData.face_smoothing` of a face under `s off` or `s 0`, and of one before any `s`
#: (the values of `geometry.creases.FLAT` and `UNGROUPED`).
SMOOTHING_OFF, NO_SMOOTHING_GROUP = -1, 0
#: The largest smoothing group number (an int64).
MAX_SMOOTHING_GROUP = (1 << 63) - 1

#: What a lenient read skips (or uses in part), by kind; `error`: strict mode
#: rejects the line (today's messages), else it is a warning in both modes.
PROBLEMS: dict[str, Problem] = {
    "vertex": Problem("vertex with bad coordinates", "vertices with bad coordinates",
                      "faces using a skipped vertex are skipped too"),
    "normal": Problem("normal with bad numbers", "normals with bad numbers",
                      "faces using a skipped normal get computed normals"),
    "texcoord": Problem("texture coordinate with bad numbers", "texture coordinates with bad numbers",
                        "faces using one get no texture coordinates"),
    "short": Problem("face with fewer than 3 vertices", "faces with fewer than 3 vertices"),
    "long": Problem(f"face of more than {MAX_FACE_CORNERS} corners", f"faces of more than {MAX_FACE_CORNERS} corners",
                    "the limit for a face (MAX_FACE_CORNERS)"),
    "corner": Problem("face with a malformed corner", "faces with a malformed corner",
                      "expected v, v/vt, v/vt/vn or v//vn with integer indices"),
    "zero": Problem("face with vertex index 0", "faces with vertex index 0",
                    "OBJ indices start at 1 (or count back from -1)"),
    "range": Problem("face with a vertex index out of range", "faces with a vertex index out of range"),
    "bad vertex": Problem("face using a skipped vertex", "faces using skipped vertices"),
    "crossing": Problem("face whose edges cross", "faces whose edges cross",
                        "such a face has no inside to fill (docs/scene-format.md, \"Faces\")"),
    "normal index": Problem("face with a bad normal index", "faces with a bad normal index",
                            "their normals are computed instead", verb="ignored the normals of"),
    "texcoord index": Problem("face with a bad texture coordinate index", "faces with a bad texture coordinate index",
                              "texture coordinates are not used", verb="ignored the texture coordinates of"),
    "smoothing": Problem("smoothing group statement with a bad group", "smoothing group statements with a bad group",
                         "expected s off or s N with an integer N >= 0; their faces stay in the group before"),
    "unknown": Problem("unknown statement", "unknown statements"),
    "overlong": Problem(f"line over {MAX_LINE_BYTES >> 20} MiB", f"lines over {MAX_LINE_BYTES >> 20} MiB",
                        "the limit for a line or statement"),
    "l": Problem("line element (l)", "line elements (l)", "lines are not drawn", error=False),
    "p": Problem("point element (p)", "point elements (p)", "points are not drawn", error=False),
    "free-form": Problem("free-form curve or surface statement", "free-form curve and surface statements",
                         "only polygons are drawn", error=False),
    "call": Problem("call or csh statement", "call or csh statements",
                    "other files are not read and commands are not run", error=False),
    "partial colour": Problem("vertex without a colour (v x y z) among vertices with one (v x y z r g b)",
                              "vertices without a colour (v x y z) among vertices with one (v x y z r g b)",
                              "the file's vertex colours are not used; the material's diffuse colour is",
                              verb="found"),
    "colour scale": Problem("vertex colour component above 1", "vertex colour components above 1",
                            "the file's colours are read as 0..255 (each component divided by 255)", error=False,
                            verb="found"),
    "colour range": Problem("vertex colour component out of range", "vertex colour components out of range",
                            "components are clamped into 0..1 (or 0..255)", error=False, verb="clamped"),
}


@dataclass(frozen=True, eq=False)
class ObjData:
    positions: np.ndarray  # (V, 3) float64
    faces: tuple[tuple[int, ...], ...]  # 0-based vertex indices, n-gons kept
    normals: np.ndarray | None  # (V, 3) per vertex, or None (see read_obj)
    face_material: tuple[str | None, ...]  # `usemtl` in force for each face
    face_group: tuple[str | None, ...]  # `g` names (space-joined) in force for each face
    face_object: tuple[str | None, ...]  # `o` name in force for each face
    mtllibs: tuple[str, ...] = ()  # material libraries named by `mtllib`, unread
    # Smoothing group per face, (F,) int64: the `s N` in force, SMOOTHING_OFF
    # for `s off` / `s 0`, NO_SMOOTHING_GROUP before any `s`; None: no `s` at all.
    face_smoothing: np.ndarray | None = None
    # When `normals` is None but some faces give normals: per corner (the
    # faces' indices in order, (C,) int64) the row of `normal_table` (N, 3),
    # -1 for the corners of faces without normals.
    corner_normals: np.ndarray | None = None
    normal_table: np.ndarray | None = None
    # Per vertex, linear RGB in 0..1 (`scene.vertex_colors`), when every `v`
    # line gives r g b; None otherwise.
    colors: np.ndarray | None = None
    # Texture coordinates (`vt`): per corner (the faces' indices in order,
    # (C,) int64) the row of `texcoord_table` (N, 2), -1 for the corners of
    # faces without usable ones; both None when no face has any.
    corner_texcoords: np.ndarray | None = None
    texcoord_table: np.ndarray | None = None
    skipped: tuple[Skip, ...] = ()  # what the read skipped or used in part, by kind (`PROBLEMS`)
    source: str = "<obj>"  # the file, as messages name it

    @property
    def warnings(self) -> tuple[str, ...]:
        """One warning per kind of line skipped (or used in part)."""
        return tuple(s.warning(self.source) for s in self.skipped)

    @property
    def skipped_lines(self) -> int:
        """Statements skipped whole (not those used in part)."""
        return sum(s.count for s in self.skipped if s.problem.verb == "skipped")

    @property
    def strict_ok(self) -> bool:
        """Whether a strict read would have accepted the file (and given this data)."""
        return not any(s.problem.error for s in self.skipped)


class _ObjError(Exception):
    """One bad OBJ statement; collected into the file's SceneError (strict),
    or counted by `kind` (a key of PROBLEMS), with `name` for the warning."""

    def __init__(self, message: str, kind: str, name: str | None = None):
        super().__init__(message)
        self.kind, self.name = kind, name


_PLURAL = {"vertex": "vertices", "normal": "normals", "texture coordinate": "texture coordinates"}
_KIND = {"vertex": "vertex", "normal": "normal", "texture coordinate": "texcoord"}


def _floats(tokens: list[str], lo: int, hi: int, what: str) -> list[float]:
    if not lo <= len(tokens) <= hi:
        count = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise _ObjError(f"{what}: expected {count} numbers, got {len(tokens)}", _KIND[what])
    out = []
    for tok in tokens:
        try:
            x = float(tok)
        except ValueError:
            raise _ObjError(f"{what}: expected a number, got {excerpt(tok)}", _KIND[what]) from None
        if not math.isfinite(x):
            raise _ObjError(f"{what}: expected a finite number, got {excerpt(tok)}", _KIND[what])
        out.append(x)
    return out


def _index(tok: str, count: int, what: str) -> int:
    """A 1-based (or negative, relative) OBJ index as a 0-based one; range is checked later
    for positive indices, since some exporters reference vertices defined further down."""
    try:
        i = int(tok)
    except ValueError:
        raise _ObjError(f"expected an integer {what} index, got {excerpt(tok)}", "corner") from None
    if i == 0:
        raise _ObjError(f"{what} index 0: OBJ indices start at 1 (or count back from -1)", "zero")
    if i < 0:
        if -i > count:
            raise _ObjError(f"{what} index {i} out of range ({count} {_PLURAL[what]} defined so far)", "range")
        return count + i
    return i - 1


_ORIGIN = [0.0, 0.0, 0.0]  # the place of a skipped vertex or normal (never used by a face)
#: Face flags (lenient reading): a corner's texture coordinate or normal index could not be used.
_BAD_TEXCOORD, _BAD_NORMAL = 1, 2


def parse_obj(text: str | Iterable[list], source: str = "<obj>", *, strict: bool = False) -> ObjData:
    """Parse OBJ text, or the lines `wavefront.read_lines` reads from a file;
    `source` names it in error and warning messages. Lenient unless
    `strict` (module docstring)."""
    # Syntax errors are found in line order, index range errors only at the
    # end; keeping the first MAX_ERRORS of each and merging gives exactly the
    # first MAX_ERRORS bad lines overall.
    errors: list[tuple[int, str]] = []
    range_errors: list[tuple[int, str]] = []
    dropped = 0
    tally = Tally()

    def bad(lineno: int, message: str, into: list[tuple[int, str]]) -> None:
        nonlocal dropped
        if len(into) < MAX_ERRORS:
            into.append((lineno, message))
        else:
            dropped += 1

    positions: list[list[float]] = []
    # Per vertex its r g b, or None; first line of a vertex with and without one.
    raw_colors: list[list[float] | None] = []
    first_colored = first_plain = 0
    color_lines: list[int] = []  # the line of each vertex with a colour
    normals: list[list[float]] = []
    texcoords: list[list[float]] = []
    n_texcoords = 0
    bad_texcoords: list[int] = []
    # Lenient: the places of vertices and normals that were skipped.
    bad_vertices: list[int] = []
    bad_normals: list[int] = []
    # Per face: line number, vertex, normal (None when a corner has none) and
    # texture coordinate indices, and (lenient) _BAD_* flags.
    faces: list[tuple[int, list[int], list[int] | None, list[int], int]] = []
    face_material: list[str | None] = []
    face_group: list[str | None] = []
    face_object: list[str | None] = []
    mtllibs: list[str] = []
    material = group = obj = None
    smoothing = NO_SMOOTHING_GROUP
    face_smoothing: list[int] = []
    seen_smoothing = False

    for start, keyword, args in statements(text):
        try:
            if keyword == OVERLONG:
                raise _ObjError(args[0], "overlong", args[1] if len(args) > 1 else "")
            if keyword == "v":
                # x y z, optionally w (rational weight) or r g b (vertex
                # colour; a seventh number, alpha, is not used).
                if len(args) not in (3, 4, 6, 7):
                    raise _ObjError(f"vertex: expected 3 coordinates (optionally w or r g b), got {len(args)}",
                                    "vertex")
                numbers = _floats(args, len(args), len(args), "vertex")
                positions.append(numbers[:3])
                if len(args) >= 6:
                    raw_colors.append(numbers[3:6])
                    color_lines.append(start)
                    first_colored = first_colored or start
                else:
                    raw_colors.append(None)
                    first_plain = first_plain or start
            elif keyword == "vn":
                normals.append(_floats(args, 3, 3, "normal"))
            elif keyword == "vt":
                uvw = _floats(args, 1, 3, "texture coordinate")
                texcoords.append([uvw[0], uvw[1] if len(uvw) > 1 else 0.0])
                n_texcoords += 1
            elif keyword == "f" or keyword == "fo":
                if len(args) < 3:
                    raise _ObjError(f"face with {len(args)} vertices: expected 3 or more", "short")
                if len(args) > MAX_FACE_CORNERS:
                    raise _ObjError(f"face with {len(args)} vertices: over the limit of {MAX_FACE_CORNERS} "
                                    "corners for a face (MAX_FACE_CORNERS)", "long")
                vidx: list[int] = []
                nidx: list[int] | None = []
                tidx: list[int] = []
                flags = 0
                for corner in args:
                    parts = corner.split("/")
                    if len(parts) > 3 or parts[0] == "":
                        raise _ObjError(f"face: expected v, v/vt, v/vt/vn or v//vn, got {excerpt(corner)}", "corner")
                    vidx.append(_index(parts[0], len(positions), "vertex"))
                    if len(parts) >= 2 and parts[1] != "":
                        try:
                            tidx.append(_index(parts[1], n_texcoords, "texture coordinate"))
                        except _ObjError:
                            if strict:
                                raise
                            flags |= _BAD_TEXCOORD
                    if len(parts) == 3 and parts[2] != "":
                        try:
                            n = _index(parts[2], len(normals), "normal")
                        except _ObjError:
                            if strict:
                                raise
                            flags |= _BAD_NORMAL
                            n = 0
                        if nidx is not None:
                            nidx.append(n)
                    else:
                        nidx = None
                faces.append((start, vidx, nidx, tidx, flags))
                face_smoothing.append(smoothing)
                face_material.append(material)
                face_group.append(group)
                face_object.append(obj)
            elif keyword == "s":
                smoothing = _smoothing_group(args)
                seen_smoothing = True
            elif keyword == "usemtl":
                material = " ".join(args) or None
            elif keyword == "g":
                group = " ".join(args) or None
            elif keyword == "o":
                obj = " ".join(args) or None
            elif keyword == "mtllib":
                mtllibs.extend(args)
            elif keyword in _IGNORED:
                # Standard OBJ statements that carry nothing this renderer draws.
                if keyword in _QUIET:
                    continue
                if keyword in _FREE_FORM:
                    tally.add("free-form", start, keyword)
                elif keyword == "l" or keyword == "p":
                    tally.add(keyword, start)
                else:
                    tally.add("call", start, keyword)
            else:
                raise _ObjError(f"unknown statement {excerpt(keyword)}", "unknown", excerpt(keyword))
        except _ObjError as e:
            if strict:
                bad(start, str(e), errors)
                continue
            tally.add(e.kind, start, e.name if e.kind != "overlong" else None)
            # A skipped vertex, normal or texture coordinate keeps its place,
            # so later indices (negative ones above all) mean what they meant.
            slot = e.name if e.kind == "overlong" else keyword
            if slot == "v" or e.kind == "vertex":
                bad_vertices.append(len(positions))
                positions.append(_ORIGIN)
                raw_colors.append(None)
            elif slot == "vn" or e.kind == "normal":
                bad_normals.append(len(normals))
                normals.append(_ORIGIN)
            elif slot == "vt" or e.kind == "texcoord":
                bad_texcoords.append(n_texcoords)
                texcoords.append([0.0, 0.0])
                n_texcoords += 1

    n_vertices = len(positions)
    n_normals = len(normals)
    pos = np.array(positions, dtype=np.float64).reshape(n_vertices, 3)
    colors = _file_colors(raw_colors, color_lines, bad_vertices, first_colored, first_plain, tally)
    if strict and colors is None and first_colored and first_plain:
        bad(max(first_colored, first_plain), "vertex colours on some vertices only (v x y z r g b and v x y z): "
            "give every vertex a colour or none", errors)
    normal_array = np.array(normals, dtype=np.float64).reshape(n_normals, 3)
    if strict:
        # Positive indices may point forward (some exporters write faces first),
        # so they are checked against the final counts.
        for start, vidx, nidx, tidx, _ in faces:
            for indices, count, what in (
                (vidx, n_vertices, "vertex"),
                (nidx or (), n_normals, "normal"),
                (tidx, n_texcoords, "texture coordinate"),
            ):
                over = [i for i in indices if i >= count]
                if over:
                    bad(start, f"{what} index {over[0] + 1} out of range ({count} {_PLURAL[what]} defined)",
                        range_errors)
        if not range_errors:
            from rasterizer.geometry.polygon_crossings import crossing_polygons, describe_crossing

            for f, i, j in crossing_polygons(pos, [face[1] for face in faces]):
                bad(faces[f][0], describe_crossing(len(faces[f][1]), i, j), range_errors)

        if errors or range_errors:
            merged = sorted(errors + range_errors, key=lambda e: e[0])
            dropped += max(0, len(merged) - MAX_ERRORS)
            lines = [f"{source}:{n}: {msg}" for n, msg in merged[:MAX_ERRORS]]
            if dropped:
                lines.append(f"{source}: ... and {dropped} more bad lines")
            raise SceneError(lines)
        kept = faces
        out_faces = tuple(tuple(face[1]) for face in kept)
    else:
        kept, keep = _usable_faces(faces, pos, n_vertices, n_normals, n_texcoords, bad_vertices, bad_normals, tally)
        if keep is not None:
            face_smoothing = [face_smoothing[i] for i in keep]
            face_material = [face_material[i] for i in keep]
            face_group = [face_group[i] for i in keep]
            face_object = [face_object[i] for i in keep]
        if bad_vertices:
            # Drop the skipped vertices' places now that every index is resolved
            # (one gather for all the faces' corners, then cut back into faces).
            good = np.ones(n_vertices, dtype=bool)
            good[bad_vertices] = False
            new_index = np.cumsum(good) - 1
            pos = pos[good]
            colors = None if colors is None else colors[good]
            n_vertices = len(pos)
            flat = new_index[np.fromiter(chain.from_iterable(face[1] for face in kept), dtype=np.int64)].tolist()
            sizes = [len(face[1]) for face in kept]
            out_faces = tuple(tuple(flat[end - k:end]) for k, end in zip(sizes, accumulate(sizes)))
        else:
            out_faces = tuple(tuple(face[1]) for face in kept)

    pos.flags.writeable = False
    if colors is not None:
        colors.flags.writeable = False
    per_vertex = _vertex_normals(out_faces, [face[2] for face in kept], normal_array, n_vertices)
    corner_normals = None
    if per_vertex is None and any(face[2] is not None for face in kept):
        corner_normals = np.fromiter(
            chain.from_iterable(face[2] if face[2] is not None else (-1,) * len(face[1]) for face in kept),
            dtype=np.int64, count=sum(len(face[1]) for face in kept))
        corner_normals.flags.writeable = False
        normal_array.flags.writeable = False
    corner_texcoords, texcoord_table = _corner_texcoords(kept, texcoords, bad_texcoords)
    smoothing_array = None
    if seen_smoothing:
        smoothing_array = np.array(face_smoothing, dtype=np.int64).reshape(len(face_smoothing))
        smoothing_array.flags.writeable = False
    return ObjData(
        positions=pos,
        faces=out_faces,
        normals=per_vertex,
        face_smoothing=smoothing_array,
        corner_normals=corner_normals,
        normal_table=normal_array if corner_normals is not None else None,
        colors=colors,
        corner_texcoords=corner_texcoords,
        texcoord_table=texcoord_table,
        face_material=tuple(face_material),
        face_group=tuple(face_group),
        face_object=tuple(face_object),
        mtllibs=tuple(mtllibs),
        skipped=tally.skips(PROBLEMS),
        source=source,
    )


def _file_colors(raw_colors, color_lines, bad_vertices, first_colored: int, first_plain: int,
                 tally) -> np.ndarray | None:
    """Per vertex linear RGB (`scene.vertex_colors.file_colors`) when every
    vertex the file gives has a colour (a skipped vertex's place gets black,
    dropped with it), else None: no colours, or some only (the vertices
    without one counted as "partial colour")."""
    if not first_colored:
        return None
    skipped = set(bad_vertices)
    plain = [i for i, c in enumerate(raw_colors) if c is None and i not in skipped]
    if plain:
        tally.add("partial colour", first_plain)
        tally.counts["partial colour"][0] = len(plain)
        return None
    from rasterizer.scene.vertex_colors import file_colors

    raw = np.array([c if c is not None else (0.0, 0.0, 0.0) for c in raw_colors], dtype=np.float64)
    if skipped:
        raw[sorted(skipped)] = 0.0
    linear, scaled_255, clamped = file_colors(raw)
    # The first line of each finding: the rows with a colour, in file order.
    given = raw[[i for i, c in enumerate(raw_colors) if c is not None]]
    if scaled_255:
        over = given > 1.0
        tally.add("colour scale", color_lines[int(np.argmax(over.any(axis=1)))])
        tally.counts["colour scale"][0] = int(np.count_nonzero(over))
    if clamped:
        out = (given < 0.0) | (given > (255.0 if scaled_255 else 1.0))
        tally.add("colour range", color_lines[int(np.argmax(out.any(axis=1)))])
        tally.counts["colour range"][0] = clamped
    return linear


def _corner_texcoords(kept, texcoords, bad_texcoords) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(per corner the texcoord row or -1, the (N, 2) table) of the faces
    `kept`, or (None, None) when no face has usable texture coordinates. A
    face's corners get -1 unless every corner names one that exists and was
    read (a face whose `vt` references are partial, out of range or name a
    skipped `vt` was counted as "texcoord index" or "texcoord" already)."""
    n = len(texcoords)
    skipped = set(bad_texcoords)
    rows: list[int] = []
    any_used = False
    for face in kept:
        vidx, tidx, flags = face[1], face[3], face[4]
        usable = (len(tidx) == len(vidx) and not flags & _BAD_TEXCOORD and max(tidx) < n
                  and (not skipped or skipped.isdisjoint(tidx)))
        if usable:
            rows.extend(tidx)
            any_used = True
        else:
            rows.extend([-1] * len(vidx))
    if not any_used:
        return None, None
    corner = np.array(rows, dtype=np.int64)
    table = np.array(texcoords, dtype=np.float64).reshape(n, 2)
    corner.flags.writeable = False
    table.flags.writeable = False
    return corner, table


def _smoothing_group(args: list[str]) -> int:
    """The group of `s ARGS`: SMOOTHING_OFF for `off` or 0, else the number."""
    if len(args) != 1:
        raise _ObjError(f"smoothing group: expected off or one integer >= 0, got {len(args)} values", "smoothing")
    token = args[0]
    if token.lower() == "off":
        return SMOOTHING_OFF
    try:
        group = int(token)
    except ValueError:
        group = -1
    if not 0 <= group <= MAX_SMOOTHING_GROUP:
        raise _ObjError(f"smoothing group: expected off or an integer in [0, 2**63), got {excerpt(token)}",
                        "smoothing")
    return group or SMOOTHING_OFF


def _usable_faces(faces, pos, n_vertices, n_normals, n_texcoords, bad_vertices, bad_normals, tally):
    """Lenient reading: the faces that can be drawn (each with its normal
    indices dropped when one cannot be used), and their indices in `faces`
    (None: all of them); what was dropped is counted in `tally`."""
    from rasterizer.geometry.polygon_crossings import crossing_polygons

    skipped_vertex = set(bad_vertices)
    skipped_normal = set(bad_normals)
    kept: list = []
    keep: list[int] = []
    for f, (start, vidx, nidx, tidx, flags) in enumerate(faces):
        if max(vidx) >= n_vertices:
            tally.add("range", start)
            continue
        if skipped_vertex and not skipped_vertex.isdisjoint(vidx):
            tally.add("bad vertex", start)
            continue
        if nidx is not None and (flags & _BAD_NORMAL or max(nidx) >= n_normals
                                 or (skipped_normal and not skipped_normal.isdisjoint(nidx))):
            tally.add("normal index", start)
            nidx = None
        if flags & _BAD_TEXCOORD or (tidx and (max(tidx) >= n_texcoords or len(tidx) != len(vidx))):
            tally.add("texcoord index", start)
        kept.append((start, vidx, nidx, tidx, flags))
        keep.append(f)
    crossing = {f for f, _, _ in crossing_polygons(pos, [face[1] for face in kept])}
    if crossing:
        for f in sorted(crossing):
            tally.add("crossing", kept[f][0])
        keep = [k for f, k in enumerate(keep) if f not in crossing]
        kept = [face for f, face in enumerate(kept) if f not in crossing]
    return kept, (None if len(keep) == len(faces) else keep)


def _vertex_normals(faces, face_normals, normals: np.ndarray, n_vertices: int) -> np.ndarray | None:
    """Per-vertex normals, when the file gives each vertex exactly one.

    OBJ normals belong to face corners; a vertex used with two different
    normals (a crease) cannot be expressed per vertex, so then None, and the
    mesh code computes its own. Unreferenced vertices get a zero normal.
    """
    if not faces or any(nidx is None for nidx in face_normals):
        return None
    out = np.zeros((n_vertices, 3), dtype=np.float64)
    seen = np.zeros(n_vertices, dtype=bool)
    for vidx, nidx in zip(faces, face_normals):
        for v, n in zip(vidx, nidx):
            vec = normals[n]
            if seen[v]:
                if not np.array_equal(out[v], vec):
                    return None
            else:
                out[v] = vec
                seen[v] = True
    out.flags.writeable = False
    return out


def read_obj(path: str | Path, *, strict: bool = False) -> ObjData:
    """Read an OBJ file (lenient unless `strict`). Missing file:
    FileNotFoundError; bad content (strict): SceneError."""
    return parse_obj(read_lines(path, "OBJ"), str(path), strict=strict)
