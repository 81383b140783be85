"""Leaf math of coverage, written once for scalars (Numba) and arrays (NumPy).

See `frontend.setup` for the conventions: edge k runs from vertex k+1 to
vertex k+2, E_k is positive inside and equals the doubled area A at vertex k.
All coverage arithmetic is int64 and exact; only depth and barycentrics,
which decide nothing about coverage, are floating point.
"""

from __future__ import annotations

from rasterizer.jit import jit

#: Bound on the rounding of `screen_depth` at a covered pixel centre, in
#: units of the triangle's largest |corner depth| (16 u, u = 2^-53).
DEPTH_ROUNDING = 16.0 * 2.0**-53


@jit
def edge_function(ax, ay, bx, by, px, py):
    """E(p) = (b - a) x (p - a), exact in int64 for fixed-point inputs."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@jit
def screen_depth(e0, e1, e2, z0, z1, z2, area):
    """Window depth, linear in screen space: sum_k (E_k / A) z_k (DESIGN section 3).

    Written as z0 + (E1 (z1 - z0) + E2 (z2 - z0)) / A, with E0 / A = 1 - (E1 + E2) / A
    implied: a triangle of constant depth (z0 = z1 = z2) then has exactly
    that depth at every pixel, so coplanar triangles facing the camera tie
    exactly and the tie rule (earlier triangle wins) decides, identically on
    every path. At a covered pixel centre the result is within DEPTH_ROUNDING
    max|z_k| of the exact value (one difference, a product, a sum, a
    division and an addition, each rounding by at most u = 2^-53 of values
    no larger than max|z_k|). The evaluation order is fixed, so NumPy and
    Numba give the same bits."""
    return z0 + (e1 * 1.0 * (z1 - z0) + e2 * 1.0 * (z2 - z0)) / (area * 1.0)


@jit
def mix3(w0, w1, w2, a0, a1, a2):
    """Barycentric interpolation w0 a0 + w1 a1 + w2 a2, every attribute's.

    Written as a0 + w1 (a1 - a0) + w2 (a2 - a0) (w0 = 1 - w1 - w2 implied),
    so a constant attribute (a0 = a1 = a2) is returned exactly, whatever
    rounding the weights carry; otherwise within a few ulps of the exact
    value. Scalars (Numba) and arrays (NumPy) alike, in the same order."""
    return a0 + w1 * (a1 - a0) + w2 * (a2 - a0)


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
