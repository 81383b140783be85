"""Model, view and projection matrices (OpenGL conventions, DESIGN section 3).

4x4 matrices act on column vectors and are named `<to>_from_<from>`.
View space: camera at the origin looking down -z, y up. Clip space is
OpenGL's: after the divide, x, y, z in [-1, 1] are inside the view volume.
"""

from __future__ import annotations

import math

import numpy as np

from rasterizer.geometry.normals import cross3
from rasterizer.scene.schema import Camera, Transform
from rasterizer.scene.world_range import unit_direction


def translation(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scaling(s) -> np.ndarray:
    return np.diag([float(s[0]), float(s[1]), float(s[2]), 1.0])


def rotation_axis(axis: int, degrees: float) -> np.ndarray:
    """Right-handed rotation about the x (0), y (1) or z (2) axis."""
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(4)
    m[i, i] = c
    m[i, j] = -s
    m[j, i] = s
    m[j, j] = c
    return m


def world_from_object(t: Transform) -> np.ndarray:
    """Scale, then rotate about x, y, z (degrees), then translate; then `matrix`."""
    m = (
        translation(t.translate)
        @ rotation_axis(2, t.rotate[2])
        @ rotation_axis(1, t.rotate[1])
        @ rotation_axis(0, t.rotate[0])
        @ scaling(t.scale)
    )
    if t.matrix is not None:
        m = np.asarray(t.matrix, dtype=np.float64) @ m
    return m


def view_from_world(camera: Camera) -> np.ndarray:
    """gluLookAt: the camera's basis as rows, then the eye moved to the origin."""
    eye = np.asarray(camera.position, dtype=np.float64)
    forward = unit_direction(np.asarray(camera.look_at, dtype=np.float64) - eye)
    right = unit_direction(cross3(forward, unit_direction(np.asarray(camera.up, dtype=np.float64))))
    up = cross3(right, forward)
    m = np.eye(4)
    m[0, :3] = right
    m[1, :3] = up
    m[2, :3] = -forward
    return m @ translation(-eye)


def clip_from_view(camera: Camera, aspect: float) -> np.ndarray:
    """gluPerspective or glOrtho; `aspect` is width / height of the image."""
    n, f = float(camera.near), float(camera.far)
    m = np.zeros((4, 4))
    if camera.projection == "perspective":
        cot = 1.0 / math.tan(math.radians(camera.fov) / 2.0)
        m[0, 0] = cot / aspect
        m[1, 1] = cot
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2.0 * f * n / (n - f)
        m[3, 2] = -1.0
    else:
        half_h = float(camera.height) / 2.0
        half_w = half_h * aspect
        m[0, 0] = 1.0 / half_w
        m[1, 1] = 1.0 / half_h
        m[2, 2] = -2.0 / (f - n)
        m[2, 3] = -(f + n) / (f - n)
        m[3, 3] = 1.0
    return m


def normal_matrix(m: np.ndarray) -> np.ndarray:
    """The inverse transpose of the upper 3x3: keeps normals perpendicular under
    non-uniform scale. Singular matrices fall back to the cofactor matrix,
    which has the same direction where the inverse exists."""
    a = m[:3, :3]
    cof = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            minor = np.delete(np.delete(a, i, axis=0), j, axis=1)
            cof[i, j] = (-1) ** (i + j) * (minor[0, 0] * minor[1, 1] - minor[0, 1] * minor[1, 0])
    det = float(np.linalg.det(a))
    # cof == det * inv(a).T; keep the sign of det so normals of mirrored
    # objects still point outward after the face winding flips.
    return cof if det >= 0 else -cof


def apply_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, 3) points through a 4x4 affine matrix (the translation added in
    place: one new array, not two)."""
    out = p @ m[:3, :3].T
    if out.dtype != np.float64 or out.ndim != 2 or not out.flags.c_contiguous:
        return out + m[:3, 3]
    out += m[:3, 3]
    return out


def apply_homogeneous(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, 3) points to (N, 4) homogeneous coordinates through a 4x4 matrix.

    Written out per row (no BLAS): a fixed evaluation order, so the result
    does not depend on the BLAS build or its thread count."""
    out = np.empty((len(p), 4))
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    for r in range(4):
        out[:, r] = x * m[r, 0] + y * m[r, 1] + z * m[r, 2] + m[r, 3]
    return out


def apply_directions(m3: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) directions through a 3x3 matrix, renormalized (zero stays zero).

    The length is the sum of squares left to right, as `np.linalg.norm`
    reduces three components, without its (N, 3) temporary; the division
    runs in place unless some length is zero."""
    out = v @ m3.T
    if out.dtype != np.float64 or out.ndim != 2 or out.shape[1] != 3 or not out.flags.c_contiguous:
        length = np.linalg.norm(out, axis=1, keepdims=True)
        return np.divide(out, length, out=np.zeros_like(out), where=length > 0)
    x, y, z = out[:, 0], out[:, 1], out[:, 2]
    length = x * x
    square = y * y
    length += square
    np.multiply(z, z, out=square)
    length += square
    np.sqrt(length, out=length)
    positive = length > 0
    length = length[:, None]
    if positive.all():
        out /= length
        return out
    return np.divide(out, length, out=np.zeros_like(out), where=positive[:, None])
