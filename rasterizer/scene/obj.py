"""Wavefront OBJ geometry: vertices, polygon faces, per-vertex normals if consistent.

Only geometry is read; texture coordinates are counted (so face references to
them can be checked) but not kept, and materials are recorded by name per
face (`usemtl`) without reading the .mtl file. Free-form curve and surface
statements are standard OBJ and are skipped; a statement that is not OBJ at
all is an error, since it usually means the file is not what it claims.

Errors are `path:LINE: message`; up to MAX_ERRORS bad lines are collected
before one SceneError is raised. The file is read line by line
(`wavefront.read_lines`): a line over `wavefront.MAX_LINE_BYTES` is a bad
line, not a MemoryError, and so is a face of more than
`geometry.triangulate.MAX_FACE_CORNERS` corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from rasterizer.geometry.triangulate import MAX_FACE_CORNERS
from rasterizer.scene.errors import SceneError
from rasterizer.scene.files import excerpt
from rasterizer.scene.wavefront import OVERLONG, read_lines, statements

__all__ = ["ObjData", "read_obj", "parse_obj", "MAX_ERRORS"]

MAX_ERRORS = 20

# Statements of the OBJ spec (and common extensions) that carry no polygon
# geometry: skipped without complaint.
_IGNORED = frozenset(
    {
        "vp", "l", "p", "s", "mg", "maplib", "usemap", "lod", "bevel", "c_interp",
        "d_interp", "shadow_obj", "trace_obj", "ctech", "stech", "cstype", "deg", "bmat",
        "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con",
        "call", "csh",
    }
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class ObjData:
    positions: np.ndarray  # (V, 3) float64
    faces: tuple[tuple[int, ...], ...]  # 0-based vertex indices, n-gons kept
    normals: np.ndarray | None  # (V, 3) per vertex, or None (see read_obj)
    face_material: tuple[str | None, ...]  # `usemtl` in force for each face
    face_group: tuple[str | None, ...]  # `g` names (space-joined) in force for each face
    face_object: tuple[str | None, ...]  # `o` name in force for each face
    mtllibs: tuple[str, ...] = ()  # material libraries named by `mtllib`, unread


class _ObjError(Exception):
    """One bad OBJ statement; collected into the file's SceneError."""


_PLURAL = {"vertex": "vertices", "normal": "normals", "texture coordinate": "texture coordinates"}


def _floats(tokens: list[str], lo: int, hi: int, what: str) -> list[float]:
    if not lo <= len(tokens) <= hi:
        count = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise _ObjError(f"{what}: expected {count} numbers, got {len(tokens)}")
    out = []
    for tok in tokens:
        try:
            x = float(tok)
        except ValueError:
            raise _ObjError(f"{what}: expected a number, got {excerpt(tok)}") from None
        if not math.isfinite(x):
            raise _ObjError(f"{what}: expected a finite number, got {excerpt(tok)}")
        out.append(x)
    return out


def _index(tok: str, count: int, what: str) -> int:
    """A 1-based (or negative, relative) OBJ index as a 0-based one; range is checked later
    for positive indices, since some exporters reference vertices defined further down."""
    try:
        i = int(tok)
    except ValueError:
        raise _ObjError(f"expected an integer {what} index, got {excerpt(tok)}") from None
    if i == 0:
        raise _ObjError(f"{what} index 0: OBJ indices start at 1 (or count back from -1)")
    if i < 0:
        if -i > count:
            raise _ObjError(f"{what} index {i} out of range ({count} {_PLURAL[what]} defined so far)")
        return count + i
    return i - 1


def parse_obj(text: str | Iterable[list], source: str = "<obj>") -> ObjData:
    """Parse OBJ text, or the lines `wavefront.read_lines` reads from a file;
    `source` names it in error messages."""
    # Syntax errors are found in line order, index range errors only at the
    # end; keeping the first MAX_ERRORS of each and merging gives exactly the
    # first MAX_ERRORS bad lines overall.
    errors: list[tuple[int, str]] = []
    range_errors: list[tuple[int, str]] = []
    dropped = 0

    def bad(lineno: int, message: str, into: list[tuple[int, str]]) -> None:
        nonlocal dropped
        if len(into) < MAX_ERRORS:
            into.append((lineno, message))
        else:
            dropped += 1

    positions: list[list[float]] = []
    normals: list[list[float]] = []
    n_texcoords = 0
    # Per face: line number, vertex, normal (None when a corner has none) and
    # texture coordinate indices.
    faces: list[tuple[int, list[int], list[int] | None, list[int]]] = []
    face_material: list[str | None] = []
    face_group: list[str | None] = []
    face_object: list[str | None] = []
    mtllibs: list[str] = []
    material = group = obj = None

    for start, keyword, args in statements(text):
        try:
            if keyword == OVERLONG:
                raise _ObjError(args[0])
            if keyword == "v":
                # x y z, optionally w (rational weight) or r g b (vertex colour): keep xyz.
                if len(args) not in (3, 4, 6, 7):
                    raise _ObjError(f"vertex: expected 3 coordinates (optionally w or r g b), got {len(args)}")
                positions.append(_floats(args, len(args), len(args), "vertex")[:3])
            elif keyword == "vn":
                normals.append(_floats(args, 3, 3, "normal"))
            elif keyword == "vt":
                _floats(args, 1, 3, "texture coordinate")
                n_texcoords += 1
            elif keyword == "f" or keyword == "fo":
                if len(args) < 3:
                    raise _ObjError(f"face with {len(args)} vertices: expected 3 or more")
                if len(args) > MAX_FACE_CORNERS:
                    raise _ObjError(f"face with {len(args)} vertices: over the limit of {MAX_FACE_CORNERS} "
                                    "corners for a face (MAX_FACE_CORNERS)")
                vidx: list[int] = []
                nidx: list[int] | None = []
                tidx: list[int] = []
                for corner in args:
                    parts = corner.split("/")
                    if len(parts) > 3 or parts[0] == "":
                        raise _ObjError(f"face: expected v, v/vt, v/vt/vn or v//vn, got {excerpt(corner)}")
                    vidx.append(_index(parts[0], len(positions), "vertex"))
                    if len(parts) >= 2 and parts[1] != "":
                        tidx.append(_index(parts[1], n_texcoords, "texture coordinate"))
                    if len(parts) == 3 and parts[2] != "":
                        n = _index(parts[2], len(normals), "normal")
                        if nidx is not None:
                            nidx.append(n)
                    else:
                        nidx = None
                faces.append((start, vidx, nidx, tidx))
                face_material.append(material)
                face_group.append(group)
                face_object.append(obj)
            elif keyword == "usemtl":
                material = " ".join(args) or None
            elif keyword == "g":
                group = " ".join(args) or None
            elif keyword == "o":
                obj = " ".join(args) or None
            elif keyword == "mtllib":
                mtllibs.extend(args)
            elif keyword in _IGNORED:
                continue  # standard OBJ statements that carry nothing this renderer uses
            else:
                raise _ObjError(f"unknown statement {excerpt(keyword)}")
        except _ObjError as e:
            bad(start, str(e), errors)

    n_vertices = len(positions)
    n_normals = len(normals)
    # Positive indices may point forward (some exporters write faces first),
    # so they are checked against the final counts.
    for start, vidx, nidx, tidx in faces:
        for indices, count, what in (
            (vidx, n_vertices, "vertex"),
            (nidx or (), n_normals, "normal"),
            (tidx, n_texcoords, "texture coordinate"),
        ):
            over = [i for i in indices if i >= count]
            if over:
                bad(start, f"{what} index {over[0] + 1} out of range ({count} {_PLURAL[what]} defined)",
                    range_errors)

    pos = np.array(positions, dtype=np.float64).reshape(n_vertices, 3)
    if not range_errors:
        from rasterizer.geometry.polygon_crossings import crossing_polygons, describe_crossing

        for f, i, j in crossing_polygons(pos, [vidx for _, vidx, _, _ in faces]):
            bad(faces[f][0], describe_crossing(len(faces[f][1]), i, j), range_errors)

    if errors or range_errors:
        merged = sorted(errors + range_errors, key=lambda e: e[0])
        dropped += max(0, len(merged) - MAX_ERRORS)
        lines = [f"{source}:{n}: {msg}" for n, msg in merged[:MAX_ERRORS]]
        if dropped:
            lines.append(f"{source}: ... and {dropped} more bad lines")
        raise SceneError(lines)

    pos.flags.writeable = False
    return ObjData(
        positions=pos,
        faces=tuple(tuple(vidx) for _, vidx, _, _ in faces),
        normals=_vertex_normals(faces, np.array(normals, dtype=np.float64).reshape(n_normals, 3), n_vertices),
        face_material=tuple(face_material),
        face_group=tuple(face_group),
        face_object=tuple(face_object),
        mtllibs=tuple(mtllibs),
    )


def _vertex_normals(faces, normals: np.ndarray, n_vertices: int) -> np.ndarray | None:
    """Per-vertex normals, when the file gives each vertex exactly one.

    OBJ normals belong to face corners; a vertex used with two different
    normals (a crease) cannot be expressed per vertex, so then None, and the
    mesh code computes its own. Unreferenced vertices get a zero normal.
    """
    if not faces or any(nidx is None for _, _, nidx, _ in faces):
        return None
    out = np.zeros((n_vertices, 3), dtype=np.float64)
    seen = np.zeros(n_vertices, dtype=bool)
    for _, vidx, nidx, _ in faces:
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


def read_obj(path: str | Path) -> ObjData:
    """Read an OBJ file. Missing file: FileNotFoundError; bad content: SceneError."""
    return parse_obj(read_lines(path, "OBJ"), str(path))
