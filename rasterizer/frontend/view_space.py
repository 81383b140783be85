"""View-space positions and unit normals for shading, in the shading precision.

Lighting is evaluated in view space (the camera at the origin), so the
packed world-space vertices and normals (and, for flat shading, face
centroids and plane normals) are moved there once per render. The camera
is rigid, so directions take its 3x3 part. One parallel Numba pass, or the
same leaves (`view_point`, `view_direction`) on columns for the NumPy
backend, term by term in a fixed order (no BLAS): the same bits either way.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.jit import jit, python_function


def view_space(view: np.ndarray, points: np.ndarray, directions: np.ndarray, dtype, backend: str):
    """View-space points and unit directions (zero stays zero) in `dtype`."""
    m = np.ascontiguousarray(view, dtype=np.float64)
    p_out = np.empty(points.shape, dtype=dtype)
    d_out = np.empty(directions.shape, dtype=dtype)
    if backend == "numba":
        view_attributes(m, np.ascontiguousarray(points, dtype=np.float64),
                        np.ascontiguousarray(directions, dtype=np.float64), p_out, d_out)
        return p_out, d_out
    p = python_function(view_point)(m, points[:, 0], points[:, 1], points[:, 2])
    a, b, c, length = python_function(view_direction)(m, directions[:, 0], directions[:, 1], directions[:, 2])
    positive = length > 0
    for col in range(3):
        p_out[:, col] = p[col]
        d_out[:, col] = np.divide((a, b, c)[col], length, out=np.zeros_like(length), where=positive)
    return p_out, d_out


@jit
def view_point(m, x, y, z):
    """A point through the affine 4x4 `m`, term by term in a fixed order (no
    BLAS), so both backends get the same bits: scalars here, columns of an
    array on the NumPy path (`view_space`)."""
    return (x * m[0, 0] + y * m[0, 1] + z * m[0, 2] + m[0, 3],
            x * m[1, 0] + y * m[1, 1] + z * m[1, 2] + m[1, 3],
            x * m[2, 0] + y * m[2, 1] + z * m[2, 2] + m[2, 3])


@jit
def view_direction(m, x, y, z):
    """A direction through m's 3x3 part (rigid: its own inverse transpose),
    and its length, the squares summed left to right."""
    a = x * m[0, 0] + y * m[0, 1] + z * m[0, 2]
    b = x * m[1, 0] + y * m[1, 1] + z * m[1, 2]
    c = x * m[2, 0] + y * m[2, 1] + z * m[2, 2]
    return a, b, c, np.sqrt(a * a + b * b + c * c)


@jit(parallel=True)
def view_attributes(m, points, directions, p_out, d_out):
    """View-space points and unit directions (zero stays zero) of N
    vertices or faces, in parallel, stored in the outputs' float type (the
    shading precision)."""
    for i in numba.prange(points.shape[0]):
        x, y, z = view_point(m, points[i, 0], points[i, 1], points[i, 2])
        p_out[i, 0], p_out[i, 1], p_out[i, 2] = x, y, z
        a, b, c, length = view_direction(m, directions[i, 0], directions[i, 1], directions[i, 2])
        if length > 0:
            d_out[i, 0], d_out[i, 1], d_out[i, 2] = a / length, b / length, c / length
        else:
            d_out[i, 0], d_out[i, 1], d_out[i, 2] = 0.0, 0.0, 0.0
