"""Leaf math of coverage, written once for scalars (Numba) and arrays (NumPy).

See `frontend.setup` for the conventions: edge k runs from vertex k+1 to
vertex k+2, E_k is positive inside and equals the doubled area A at vertex k.
All coverage arithmetic is int64 and exact; only depth and barycentrics,
which decide nothing about coverage, are floating point.
"""

from __future__ import annotations

from rasterizer.jit import jit


@jit
def edge_function(ax, ay, bx, by, px, py):
    """E(p) = (b - a) x (p - a), exact in int64 for fixed-point inputs."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@jit
def screen_depth(e0, e1, e2, z0, z1, z2, area):
    """Window depth, linear in screen space: sum_k (E_k / A) z_k (DESIGN section 3).

    The evaluation order is fixed, so NumPy and Numba give the same bits."""
    return (e0 * 1.0 * z0 + e1 * 1.0 * z1 + e2 * 1.0 * z2) / (area * 1.0)


@jit
def perspective_weights(e0, e1, e2, iw0, iw1, iw2):
    """Perspective-correct barycentrics from screen-space ones.

    Attributes are affine in clip space, so b_k = (l_k / w_k) / sum_j (l_j / w_j)
    with l_k = E_k / A; the 1 / A cancels."""
    q0 = e0 * 1.0 * iw0
    q1 = e1 * 1.0 * iw1
    q2 = e2 * 1.0 * iw2
    s = q0 + q1 + q2
    return q0 / s, q1 / s, q2 / s
