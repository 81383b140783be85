"""An object's inline mesh, `mesh = {positions, faces, normals}`: lists or NumPy arrays of vertex
rows and face indices, checked row by row with at most MAX_ROW_ERRORS errors per array.

NumPy arrays are accepted wherever a list of numbers is, so notebooks can
pass large meshes without building Python lists.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from rasterizer.scene.checks import INVALID, Validator, as_row, describe, fmt_vec, is_int, is_number, to_float
from rasterizer.scene.schema import MeshSpec

INLINE_MESH_KEYS = ("positions", "faces", "normals")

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
    normals = None
    if "normals" in t:
        normals = _points(v, t["normals"], path + ("normals",), "normal", nonzero=True)
        if normals is not INVALID and n_vertices is not None and len(normals) != n_vertices:
            normals = v.fail(
                path + ("normals",),
                f"{n_vertices} normals (one per vertex, like positions)",
                None,
                got_text=str(len(normals)),
            )
    if positions is INVALID or faces is INVALID or normals is INVALID:
        return INVALID
    if not _simple_faces(v, positions, faces, path + ("faces",)):
        return INVALID
    return MeshSpec(kind="inline", positions=positions, faces=faces, normals=normals)


def _too_many(v: Validator, path: tuple, bad: int, what: str) -> None:
    if bad > MAX_ROW_ERRORS:
        v.err.add(path, f"... and {bad - MAX_ROW_ERRORS} more bad {what}")


def _points(v: Validator, value: object, path: tuple, what: str, *, nonzero: bool = False) -> Any:
    """A (N, 3) array of finite numbers, returned as a read-only float64 copy."""
    expected = "a list of [x, y, z] rows or an (N, 3) array"
    if isinstance(value, np.ma.MaskedArray):
        return v.fail(path, expected + " (not a masked array: a masked entry has no value to draw)", value,
                      got_text=f"a masked array of shape {value.shape}")
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf" or value.ndim != 2 or value.shape[1] != 3:
            if value.ndim == 0 or value.dtype.kind != "O":
                return v.fail(path, expected, value)
            value = list(value)  # ragged object array: check row by row below
        else:
            arr = np.array(value, dtype=np.float64)
            ok = np.isfinite(arr).all(axis=1)
            if nonzero:
                ok &= arr.any(axis=1)
            bad_rows = np.flatnonzero(~ok)
            for i in bad_rows[:MAX_ROW_ERRORS]:
                v.fail(path + (int(i),), "3 finite numbers" + (", not all zero" if nonzero else ""),
                       None, got_text=fmt_vec(arr[i].tolist()))
            _too_many(v, path, len(bad_rows), f"{what} rows")
            if len(bad_rows):
                return INVALID
            arr.flags.writeable = False
            return arr
    if not isinstance(value, (list, tuple)):
        return v.fail(path, expected, value)
    rows = []
    bad = 0
    for i, row in enumerate(value):
        items = as_row(row)
        ok = (
            items is not None
            and len(items) == 3
            and all(is_number(x) for x in items)
        )
        if ok:
            vec = [to_float(x) for x in items]  # type: ignore[union-attr]
            ok = all(math.isfinite(x) for x in vec) and (not nonzero or any(vec))
        if not ok:
            bad += 1
            if bad <= MAX_ROW_ERRORS:
                v.fail(path + (i,), "3 finite numbers" + (", not all zero" if nonzero else ""), row)
            continue
        rows.append(vec)
    _too_many(v, path, bad, f"{what} rows")
    if bad:
        return INVALID
    arr = np.array(rows, dtype=np.float64).reshape(len(rows), 3)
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
            arr = value.astype(np.int64)
            bad_mask = (arr < 0).any(axis=1)
            if n_vertices is not None:
                bad_mask |= (arr >= n_vertices).any(axis=1)
            bad_rows = np.flatnonzero(bad_mask)
            for i in bad_rows[:MAX_ROW_ERRORS]:
                v.fail(path + (int(i),), _index_range(n_vertices), None,
                       got_text=fmt_vec(arr[i].tolist()))
            _too_many(v, path, len(bad_rows), "faces")
            if len(bad_rows):
                return INVALID
            arr.flags.writeable = False
            return arr
        if value.dtype.kind == "O" and value.ndim == 1:
            value = list(value)
        else:
            return v.fail(path, expected, value)
    if not isinstance(value, (list, tuple)):
        return v.fail(path, expected, value)
    out = []
    bad = 0
    for i, face in enumerate(value):
        problem = None
        items = as_row(face)
        if items is None or not all(is_int(x) for x in items):
            problem = ("a list of integer vertex indices", describe(face))
        elif len(items) < 3:
            problem = ("3 or more vertex indices", str(len(items)))
        else:
            idx = [int(x) for x in items]
            if min(idx) < 0 or (n_vertices is not None and max(idx) >= n_vertices):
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


def _simple_faces(v: Validator, positions: np.ndarray, faces: tuple, path: tuple) -> bool:
    """Reject faces whose edges cross (bow-ties, pentagrams): they have no
    well-defined inside (`geometry.polygon_crossings`)."""
    from rasterizer.geometry.polygon_crossings import crossing_polygons, describe_crossing

    crossing = crossing_polygons(positions, faces)
    for f, i, j in crossing[:MAX_ROW_ERRORS]:
        v.err.add(path + (f,), describe_crossing(len(faces[f]), i, j))
    _too_many(v, path, len(crossing), "faces")
    return not crossing


def _index_range(n_vertices: int | None) -> str:
    if n_vertices is None:
        return "vertex indices >= 0"
    if n_vertices == 0:
        return "vertex indices, but there are no vertices"
    return f"vertex indices in [0, {n_vertices - 1}] ({n_vertices} vertices)"
