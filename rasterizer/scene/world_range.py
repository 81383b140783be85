"""The world range (`conventions.MAX_COORDINATE`): points and scales a scene may hold.

Coordinates near the float64 limit cannot render correctly: squared
lengths overflow to inf (a plain `norm` of a point at 1e200 is inf), the
normal matrix of a 1e300 scale overflows, and a camera at 1e200 cannot see
a unit sphere beside it (1e200 + 1 == 1e200). So validation bounds every
point and scale, and an object's extent once transformed, and says so with
the key path; within the bound the pipeline is exact to float64 rounding
(tests/test_world_range.py renders at the bound, warnings as errors).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rasterizer.conventions import MAX_COORDINATE
from rasterizer.scene.checks import INVALID, Validator, fmt_vec

def unit_direction(vec) -> np.ndarray:
    """vec / |vec| for a finite nonzero vec, scaled by its largest component
    first so |vec|**2 neither overflows (a look_at 1e300 away) nor underflows
    (a camera 1e-200 from it): directions may have any length."""
    vec = np.asarray(vec, dtype=np.float64)
    vec = vec / np.abs(vec).max()
    return vec / np.linalg.norm(vec)


POINT_WHAT = f"3 numbers within +-{MAX_COORDINATE:g} (the supported world range)"


def point(v: Validator, value: object, path: tuple) -> Any:
    """A 3-vector position within the world range."""
    out = v.vec3(value, path)
    if out is not INVALID and max(abs(x) for x in out) > MAX_COORDINATE:
        return v.fail(path, POINT_WHAT, value, got_text=fmt_vec(out))
    return out


def scale_in_range(v: Validator, scale: tuple, path: tuple, raw: object) -> Any:
    """Scale factors with magnitudes in [1 / MAX_COORDINATE, MAX_COORDINATE]."""
    lo = 1.0 / MAX_COORDINATE
    if any(not lo <= abs(s) <= MAX_COORDINATE for s in scale):
        return v.fail(path, f"nonzero scale factors with magnitudes in [{lo:g}, {MAX_COORDINATE:g}]", raw,
                      got_text=fmt_vec(scale))
    return scale


def object_extent(transform, half_extent: float) -> float:
    """A bound on the largest world coordinate magnitude an object reaches
    under `transform` (scale, rotate, translate, then `matrix`), given the
    largest magnitude of its object-space coordinates: a rotation can turn
    a point's whole length onto one axis (sqrt(3) times its largest
    coordinate), and a matrix adds at most its max-row-sum norm."""
    reach = max(abs(s) for s in transform.scale) * half_extent * 3.0 ** 0.5 + max(abs(x) for x in transform.translate)
    if transform.matrix is not None:
        m = np.asarray(transform.matrix, dtype=np.float64)
        reach = float((np.abs(m[:3, :3]).sum(axis=1) * reach + np.abs(m[:3, 3])).max())
    return float(reach)


def mesh_half_extent(mesh) -> float:
    """The largest magnitude of a mesh spec's object-space coordinates (a bound for primitives)."""
    if mesh.kind == "primitive":
        p = mesh.params
        if mesh.primitive in ("sphere", "uv-sphere"):
            return float(p.get("radius", 1.0))
        if mesh.primitive in ("cube", "plane"):
            return float(p.get("size", 1.0)) / 2.0
        return 4.0  # teapot: Newell's patches lie within |x|, |y|, |z| < 4
    positions = mesh.positions
    if positions is None and mesh.kind == "file" and mesh.path is not None:
        from rasterizer.scene.obj_scene import read_obj_cached

        positions = read_obj_cached(mesh.path).positions
    return float(np.abs(positions).max()) if positions is not None and len(positions) else 0.0


def check_extent(v: Validator, transform, half_extent: float, path: tuple) -> None:
    """An error at `path` when the transformed object leaves the world range."""
    if half_extent > MAX_COORDINATE:
        v.err.add(path, f"mesh coordinates reach {half_extent:.3g}; expected them within +-{MAX_COORDINATE:g} "
                        "(the supported world range): scale the mesh down")
        return
    with np.errstate(over="ignore", invalid="ignore"):
        reach = object_extent(transform, half_extent)
    if not reach <= MAX_COORDINATE:
        v.err.add(path, f"the object reaches {reach:.3g} in world space once transformed; expected it within "
                        f"+-{MAX_COORDINATE:g} (the supported world range): scale the scene down")


__all__ = ["unit_direction", "POINT_WHAT", "point", "scale_in_range", "object_extent", "mesh_half_extent", "check_extent"]
