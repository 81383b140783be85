"""An object's inline mesh, `mesh = {positions, faces, normals, colors, uvs}`: lists or NumPy arrays of
vertex rows and face indices, checked row by row with at most MAX_ROW_ERRORS errors per array.
`colors` are linear RGB per vertex in [0, 1], the diffuse colour there
(docs/scene-format.md, "Vertex colours"); `uvs` are [u, v] texture coordinates per vertex, any
finite numbers (docs/scene-format.md, "Textures").

NumPy arrays are accepted wherever a list of numbers is, so notebooks can
pass large meshes without building Python lists.

Both are checked whole-array, with no Python work per row: an array by its
dtype and shape, a list of rows (what TOML gives) by the set of its rows'
types and lengths and of its numbers' types, taken with `map` and `set` at
C speed, then converted with one `np.array`. Only a list that fails those
tests (a string, a bool, a ragged row, an int beyond int64) is walked row
by row, which finds and words each bad row exactly as before. A face has at
most `geometry.triangulate.MAX_FACE_CORNERS` corners.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import chain
from typing import Any

import numpy as np

from rasterizer.geometry.triangulate import MAX_FACE_CORNERS
from rasterizer.scene.checks import INVALID, Validator, as_row, describe, fmt_vec, is_int, is_number, to_float
from rasterizer.scene.schema import MeshSpec

INLINE_MESH_KEYS = ("positions", "faces", "normals", "colors", "uvs")

#: Bad rows reported per array before the rest are summarised; a broken
#: 100k-vertex mesh should not print 100k lines.
MAX_ROW_ERRORS = 5


def check_inline_mesh(v: Validator, t: Mapping, path: tuple) -> Any:
    for key in t:
        if key not in INLINE_MESH_KEYS:
            v.unknown_key(path + (key,), INLINE_MESH_KEYS)
    for key in ("positions", "faces"):
        if key not in t:
            v.err.add(path + (key,), "missing; an inline mesh needs positions and faces")
    positions = _points(v, t["positions"], path + ("positions",), "vertex") if "positions" in t else INVALID
    n_vertices = None if positions is INVALID else len(positions)
    faces = _faces(v, t["faces"], path + ("faces",), n_vertices) if "faces" in t else INVALID
    normals = _per_vertex(v, t, "normals", path, n_vertices, "normal", "normals", nonzero=True)
    colors = _per_vertex(v, t, "colors", path, n_vertices, "colour", "colours (one [r, g, b] per vertex", unit=True)
    uvs = _per_vertex(v, t, "uvs", path, n_vertices, "texture coordinate",
                      "texture coordinates (one [u, v] per vertex", width=2)
    if positions is INVALID or faces is INVALID or normals is INVALID or colors is INVALID or uvs is INVALID:
        return INVALID
    if not _simple_faces(v, positions, faces, path + ("faces",)):
        return INVALID
    return MeshSpec(kind="inline", positions=positions, faces=faces, normals=normals, colors=colors, uvs=uvs)


def _per_vertex(v: Validator, t: Mapping, key: str, path: tuple, n_vertices, row: str, plural: str,
                **wanted) -> Any:
    """An optional per-vertex array `t[key]` (normals, colours): None when
    absent, INVALID when a row is bad or there is not one per vertex."""
    if key not in t:
        return None
    rows = _points(v, t[key], path + (key,), row, **wanted)
    if rows is not INVALID and n_vertices is not None and len(rows) != n_vertices:
        per = ", like positions)" if "(" in plural else " (one per vertex, like positions)"
        rows = v.fail(path + (key,), f"{n_vertices} {plural}{per}", None, got_text=str(len(rows)))
    return rows


def _too_many(v: Validator, path: tuple, bad: int, what: str) -> None:
    if bad > MAX_ROW_ERRORS:
        v.err.add(path, f"... and {bad - MAX_ROW_ERRORS} more bad {what}")


def _row_wanted(nonzero: bool, unit: bool, width: int = 3) -> str:
    """What one row was expected to be."""
    return f"{width} finite numbers" + (", not all zero" if nonzero else "") + (", each in [0, 1]" if unit else "")


def _good_rows(arr: np.ndarray, nonzero: bool, unit: bool) -> np.ndarray:
    """Per row of (N, width) `arr`: finite (and not all zero, and in [0, 1], when asked)."""
    ok = np.isfinite(arr).all(axis=1)
    if nonzero:
        ok &= arr.any(axis=1)
    if unit:
        ok &= ((arr >= 0.0) & (arr <= 1.0)).all(axis=1)
    return ok


def _points(v: Validator, value: object, path: tuple, what: str, *, nonzero: bool = False,
            unit: bool = False, width: int = 3) -> Any:
    """A (N, width) array of finite numbers (`unit`: each in [0, 1]), returned as a read-only float64
    copy; `width` 3 (points, normals, colours) or 2 (texture coordinates)."""
    expected = ("a list of [u, v] rows or an (N, 2) array" if width == 2 else
                "a list of [r, g, b] rows or an (N, 3) array" if unit else "a list of [x, y, z] rows or an (N, 3) array")
    if isinstance(value, np.ma.MaskedArray):
        return v.fail(path, expected + " (not a masked array: a masked entry has no value to draw)", value,
                      got_text=f"a masked array of shape {value.shape}")
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf" or value.ndim != 2 or value.shape[1] != width:
            if value.ndim == 0 or value.dtype.kind != "O":
                return v.fail(path, expected, value)
            value = list(value)  # ragged object array: check row by row below
        else:
            arr = np.array(value, dtype=np.float64)
            ok = _good_rows(arr, nonzero, unit)
            bad_rows = np.flatnonzero(~ok)
            for i in bad_rows[:MAX_ROW_ERRORS]:
                v.fail(path + (int(i),), _row_wanted(nonzero, unit, width), None,
                       got_text=fmt_vec(arr[i].tolist()))
            _too_many(v, path, len(bad_rows), f"{what} rows")
            if len(bad_rows):
                return INVALID
            arr.flags.writeable = False
            return arr
    if not isinstance(value, (list, tuple)):
        return v.fail(path, expected, value)
    arr = _number_rows(value, width)
    if arr is not None:
        return _finite_rows(v, arr, value, path, what, nonzero, unit, width)
    rows = []
    bad = 0
    for i, row in enumerate(value):
        items = as_row(row)
        ok = (
            items is not None
            and len(items) == width
            and all(is_number(x) for x in items)
        )
        if ok:
            vec = [to_float(x) for x in items]  # type: ignore[union-attr]
            ok = (all(math.isfinite(x) for x in vec) and (not nonzero or any(vec))
                  and (not unit or all(0.0 <= x <= 1.0 for x in vec)))
        if not ok:
            bad += 1
            if bad <= MAX_ROW_ERRORS:
                v.fail(path + (i,), _row_wanted(nonzero, unit, width), row)
            continue
        rows.append(vec)
    _too_many(v, path, bad, f"{what} rows")
    if bad:
        return INVALID
    arr = np.array(rows, dtype=np.float64).reshape(len(rows), width)
    arr.flags.writeable = False
    return arr


_ROW_TYPES = {list, tuple}


def _numbers(types: set, kinds: tuple) -> bool:
    """Every type in `types` is one of `kinds` and none a boolean (`True == 1`, but not here)."""
    return all(issubclass(t, kinds) and not issubclass(t, (bool, np.bool_)) for t in types)


def _number_rows(value: list | tuple, width: int = 3) -> np.ndarray | None:
    """A list of rows of `width` numbers as an (N, width) float64 array, without
    a Python call per row; None when it is anything else (the caller's
    row-by-row check then finds and reports what)."""
    if not value or not set(map(type, value)) <= _ROW_TYPES or set(map(len, value)) != {width}:
        return None
    if not _numbers(set(map(type, chain.from_iterable(value))), (int, float, np.integer, np.floating)):
        return None
    try:
        return np.array(value, dtype=np.float64)
    except (OverflowError, ValueError, TypeError):  # an int beyond float range: the row check words it
        return None


def _finite_rows(v: Validator, arr: np.ndarray, value: list | tuple, path: tuple, what: str,
                 nonzero: bool, unit: bool = False, width: int = 3) -> Any:
    """`arr` (the rows of `value`) read-only, once no row is infinite, NaN, (`nonzero`) all zero or
    (`unit`) outside [0, 1]."""
    ok = _good_rows(arr, nonzero, unit)
    bad_rows = np.flatnonzero(~ok)
    for i in bad_rows[:MAX_ROW_ERRORS]:
        v.fail(path + (int(i),), _row_wanted(nonzero, unit, width), value[int(i)])
    _too_many(v, path, len(bad_rows), f"{what} rows")
    if len(bad_rows):
        return INVALID
    arr.flags.writeable = False
    return arr


def _faces(v: Validator, value: object, path: tuple, n_vertices: int | None) -> Any:
    """Faces of 3 or more indices in [0, n_vertices) (n_vertices None: >= 0):
    a read-only (F, k) int64 array when every face has k corners (always for
    an integer array), else a tuple of index tuples. Arrays stay arrays, so a
    million-face mesh from NumPy costs no per-face Python object."""
    expected = "a list of faces (lists of 3 or more vertex indices) or an (F, k) integer array"
    if isinstance(value, np.ma.MaskedArray):
        return v.fail(path, expected + " (not a masked array: a masked index names no vertex)", value,
                      got_text=f"a masked array of shape {value.shape}")
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iu" and value.ndim == 2:
            if value.shape[1] < 3 and value.shape[0] > 0:
                return v.fail(path, "faces of 3 or more vertex indices", value)
            if value.shape[1] > MAX_FACE_CORNERS and value.shape[0] > 0:
                return v.fail(path, _MOST_CORNERS, value)
            arr = value.astype(np.int64)
            return _faces_in_range(v, arr, path, n_vertices, lambda i: arr[i].tolist(), arr)
        if value.dtype.kind == "O" and value.ndim == 1:
            value = list(value)
        else:
            return v.fail(path, expected, value)
    if not isinstance(value, (list, tuple)):
        return v.fail(path, expected, value)
    packed = _index_rows(value)
    if packed is not None:
        indices, offsets, uniform = packed
        faces = value
        out = indices if uniform else tuple(map(tuple, faces))
        return _faces_in_range(v, indices, path, n_vertices, lambda i: list(faces[i]), out, offsets)
    out = []
    bad = 0
    for i, face in enumerate(value):
        problem = None
        items = as_row(face)
        if items is None or not all(is_int(x) for x in items):
            problem = ("a list of integer vertex indices", describe(face))
        elif len(items) < 3:
            problem = ("3 or more vertex indices", str(len(items)))
        elif len(items) > MAX_FACE_CORNERS:
            problem = (_MOST_CORNERS, str(len(items)))
        else:
            idx = [int(x) for x in items]
            if min(idx) < 0 or max(idx) >= (_NO_INDEX if n_vertices is None else n_vertices):
                problem = (_index_range(n_vertices), fmt_vec(idx))
        if problem is not None:
            bad += 1
            if bad <= MAX_ROW_ERRORS:
                v.fail(path + (i,), problem[0], None, got_text=problem[1])
            continue
        out.append(tuple(idx))
    _too_many(v, path, bad, "faces")
    if bad:
        return INVALID
    if out and all(len(f) == len(out[0]) for f in out):
        arr = np.array(out, dtype=np.int64)
        arr.flags.writeable = False
        return arr
    return tuple(out)


#: What a face over the limit was expected to be.
_MOST_CORNERS = f"at most {MAX_FACE_CORNERS} vertex indices (the limit for a face, MAX_FACE_CORNERS)"


def _index_rows(value: list | tuple) -> tuple[np.ndarray, np.ndarray | None, bool] | None:
    """A list of faces of 3 to MAX_FACE_CORNERS integers, packed without a
    Python call per face: (F, k) int64 indices, None, True when every face
    has k corners, else flat indices, (F + 1,) offsets, False (for ragged
    faces only plain ints, which the tuples kept then hold as they are).
    None when it is anything else (the row-by-row check finds what)."""
    if not value or not set(map(type, value)) <= _ROW_TYPES:
        return None
    sizes = np.fromiter(map(len, value), dtype=np.int64, count=len(value))
    lo, hi = int(sizes.min()), int(sizes.max())
    if lo < 3 or hi > MAX_FACE_CORNERS:
        return None
    types = set(map(type, chain.from_iterable(value)))
    if not (_numbers(types, (int, np.integer)) if lo == hi else types <= {int}):
        return None
    try:
        if lo == hi:
            return np.array(value, dtype=np.int64), None, True
        offsets = np.zeros(len(value) + 1, dtype=np.int64)
        np.cumsum(sizes, out=offsets[1:])
        return np.fromiter(chain.from_iterable(value), dtype=np.int64, count=int(offsets[-1])), offsets, False
    except OverflowError:  # an index beyond int64: the row check words it
        return None


def _faces_in_range(v: Validator, indices: np.ndarray, path: tuple, n_vertices: int | None, row,
                    out: Any, offsets: np.ndarray | None = None) -> Any:
    """`out` (read-only if an array) once every index is in [0, n_vertices):
    `indices` (F, k), or flat with face f at offsets[f]:offsets[f + 1];
    `row(f)` is face f's indices for a message."""
    bad_index = indices < 0
    if n_vertices is not None:
        bad_index |= indices >= n_vertices
    if offsets is None:
        bad_mask = bad_index.any(axis=1)
    else:
        bad_mask = np.logical_or.reduceat(bad_index, offsets[:-1]) if len(indices) else np.zeros(0, dtype=bool)
    bad_rows = np.flatnonzero(bad_mask)
    for i in bad_rows[:MAX_ROW_ERRORS]:
        v.fail(path + (int(i),), _index_range(n_vertices), None, got_text=fmt_vec(row(int(i))))
    _too_many(v, path, len(bad_rows), "faces")
    if len(bad_rows):
        return INVALID
    if isinstance(out, np.ndarray):
        out.flags.writeable = False
    return out


def _simple_faces(v: Validator, positions: np.ndarray, faces: tuple, path: tuple) -> bool:
    """Reject faces whose edges cross (bow-ties, pentagrams): they have no
    well-defined inside (`geometry.polygon_crossings`)."""
    from rasterizer.geometry.polygon_crossings import crossing_polygons, describe_crossing

    crossing = crossing_polygons(positions, faces)
    for f, i, j in crossing[:MAX_ROW_ERRORS]:
        v.err.add(path + (f,), describe_crossing(len(faces[f]), i, j))
    _too_many(v, path, len(crossing), "faces")
    return not crossing


#: No vertex index reaches this (int64), even when the vertex count is unknown.
_NO_INDEX = 1 << 63


def _index_range(n_vertices: int | None) -> str:
    if n_vertices is None:
        return "vertex indices >= 0 (below 2**63)"
    if n_vertices == 0:
        return "vertex indices, but there are no vertices"
    return f"vertex indices in [0, {n_vertices - 1}] ({n_vertices} vertices)"
