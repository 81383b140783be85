"""Hard shadows from depth maps: is a shaded point seen by the light?

Seed 001_6545eaca3e1f0f5a.txt ("Shadows"): a shadow algorithm determines
which surfaces can be seen from the light source. A shadow map is that
visibility computed once per light, by the renderer's own front end and
z-buffer, from the light (`passes.light_depth_pass`): per texel, the
distance along the light's view axis to the nearest surface. A point is lit
when it is no farther from the light than the map says, up to a bias.

One light has one view (a spot: a perspective map; a directional light: an
orthographic map) or six (a point light, or a spot whose cone is too wide
for one map: a cube map of 90-degree views). Each view is a row of the
shadow-view table (`S_*` columns), in the camera's view space, like the
light table:

  S_MATRIX   3 x 4: the light view's coordinates of a camera-view point
  S_ORTHO    1 for an orthographic view, 0 for a perspective one
  S_SCALE    NDC per unit: cot(fov / 2), or 1 / half side (orthographic)
  S_SIZE     the map's side N (texels)
  S_TEXEL_A, S_TEXEL_B  one texel's width at light depth d: A d + B
  S_BIAS, S_SLOPE       the depth bias in texels: constant, and times tan(theta)
  S_PCF      the percentage-closer filter's radius r in texels (0: one tap)

The test, for light depth d of the point and map depth m of a tap:

  lit  iff  d - bias <= m,   bias = texel(d) (S_BIAS + S_SLOPE tan(theta) (1 + ring))

with theta the angle between the normal and the direction to the light
(tan clamped to TAN_MAX, where N.L is 0 or below: those points get no
diffuse or specular light anyway) and ring the tap's Chebyshev distance from
the centre tap. Why this bias: the map holds the depth at its texel's
centre, and the shaded point lies up to 0.71 texel from it (a tap `ring`
texels out, up to ring + 0.71): across that offset a plane tilted by theta
changes depth by up to (ring + 0.71) texel tan(theta), which the slope term
covers with S_SLOPE = 1; the constant term covers the rest (the map's
float64 depth and the front end's 1/256-texel snapping are far below a
texel; curved surfaces between texel centres). Both scale with the texel,
so a finer map biases less: at the default 1024 texels, a spot with a 60
degree cone 5 units above the floor shifts the shadow's edge by a few
thousandths of a unit, below a screen pixel (no visible peter-panning).

The factor is 1 (lit) outside every view (a spot's cone is inside its map;
a directional map covers the scene's bounds) and behind a perspective view.
With PCF, the fraction of lit taps (a (2r + 1)^2 box, clamped at the map's
edge). The same leaf runs on one point (the batched lighting,
`lighting_kernels`) and on arrays (the NumPy path), as the other lighting
leaves do; the float32 twin (`shading.float32`) computes it in float32.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit
from rasterizer.shading import models as md
from rasterizer.shading import tables as tb

S_MATRIX, S_ORTHO, S_SCALE, S_SIZE, S_TEXEL_A, S_TEXEL_B, S_BIAS, S_SLOPE, S_PCF = 0, 12, 13, 14, 15, 16, 17, 18, 19
SHADOW_COLUMNS = 20
#: tan(theta) of the slope bias is clamped here (84 degrees).
TAN_MAX = 10.0
#: The perspective divide's floor: behind the light's eye the point is lit anyway.
W_FLOOR = 1e-30


@jit
def has_views(lights, i, views, maps):
    """Whether light i names shadow views, and the tables hold them (a light
    table and maps that do not match are no shadows, never a read out of
    bounds in a kernel)."""
    first = int(lights[i, tb.L_SHADOW])
    count = int(lights[i, tb.L_SHADOW_VIEWS])
    return count > 0 and first >= 0 and first + count <= views.shape[0] and views.shape[0] == maps.shape[0]


@jit
def shadow_factor(px, py, pz, ndl, lights, i, views, maps):
    """How much of light i reaches view-space point p (1 lit, 0 shadowed,
    between with PCF), `ndl` the unit normal's N.L (see the module doc)."""
    first = int(lights[i, tb.L_SHADOW])
    count = int(lights[i, tb.L_SHADOW_VIEWS])
    # The view that sees p most head-on: the largest light depth (a cube
    # map's face is the major axis of p - light).
    best = -(views[first, S_MATRIX + 8] * px + views[first, S_MATRIX + 9] * py + views[first, S_MATRIX + 10] * pz
             + views[first, S_MATRIX + 11])
    view = first + 0 * (px != px)  # an int, or an int array beside the points
    for f in range(first + 1, first + count):
        dz = -(views[f, S_MATRIX + 8] * px + views[f, S_MATRIX + 9] * py + views[f, S_MATRIX + 10] * pz
               + views[f, S_MATRIX + 11])
        view = view + (f - view) * (dz > best)
        best = np.maximum(best, dz)
    # p in the view's light space, projected as the front end does (`screen_math.viewport`).
    x = views[view, S_MATRIX] * px + views[view, S_MATRIX + 1] * py + views[view, S_MATRIX + 2] * pz \
        + views[view, S_MATRIX + 3]
    y = views[view, S_MATRIX + 4] * px + views[view, S_MATRIX + 5] * py + views[view, S_MATRIX + 6] * pz \
        + views[view, S_MATRIX + 7]
    depth = best
    ortho = views[view, S_ORTHO]
    size = views[view, S_SIZE]
    ahead = 1.0 - (1.0 - ortho) * (depth <= 0.0)
    inv_w = 1.0 / np.maximum(ortho + (1.0 - ortho) * depth, W_FLOOR)
    u = (x * views[view, S_SCALE] * inv_w + 1.0) * 0.5 * size
    v = (1.0 - y * views[view, S_SCALE] * inv_w) * 0.5 * size
    inside = ahead * (u >= 0.0) * (u <= size) * (v >= 0.0) * (v <= size)
    n = int(views[first, S_SIZE])
    col = np.int64(np.minimum(np.maximum(np.floor(u), 0.0), size - 1.0))
    row = np.int64(np.minimum(np.maximum(np.floor(v), 0.0), size - 1.0))
    # The slope bias: tan(theta) from the unit normal's N.L.
    c = md.clamp01(ndl)
    tan = np.minimum(np.sqrt(np.maximum(1.0 - c * c, 0.0)) / np.maximum(c, 1.0 / TAN_MAX), TAN_MAX)
    texel = views[view, S_TEXEL_A] * depth + views[view, S_TEXEL_B]
    constant, slope = views[view, S_BIAS], views[view, S_SLOPE]
    r = int(views[first, S_PCF])
    radius = views[first, S_PCF]
    # Percentage-closer filtering: the share of the (2r + 1)^2 taps that see p
    # (the float counters keep the twin in float32: an int times float32 is float64).
    lit = px * 0.0
    taps = px * 0.0
    one = px * 0.0 + 1.0  # a bool times it is the float type (plus a bool would be float64 in the twin)
    fdr = -radius
    for dr in range(-r, r + 1):
        fdc = -radius
        for dc in range(-r, r + 1):
            ring = np.maximum(np.abs(fdr), np.abs(fdc))
            bias = texel * (constant + slope * tan * (1.0 + ring))
            rr = np.minimum(np.maximum(row + dr, 0), n - 1)
            cc = np.minimum(np.maximum(col + dc, 0), n - 1)
            lit = lit + one * (depth - bias <= maps[view, rr, cc])
            taps = taps + 1.0
            fdc = fdc + 1.0
        fdr = fdr + 1.0
    return inside * (lit / taps) + (1.0 - inside)


def light_shadow_factors(px, py, pz, nx, ny, nz, lights, views, maps):
    """The NumPy path's shadow factors, (L, N): `shadow_factor` of every
    light that casts shadows (1 for the others) at N view-space points with
    normals n (as `illuminate` receives them), with N.L computed by the
    same leaves in the same order as `illuminate` (so the same bits as the
    batched lighting). Runs the lighting precision's plain-Python body."""
    from rasterizer.jit import python_function
    from rasterizer.shading.float32 import for_precision

    precision = "float32" if px.dtype == np.float32 else "float64"
    factor = python_function(for_precision(shadow_factor, precision))
    direction = python_function(for_precision(light_direction, precision))
    out = np.ones((lights.shape[0], len(px)), dtype=px.dtype)
    for i in range(lights.shape[0]):
        if not has_views(lights, i, views, maps):
            continue
        out[i] = factor(px, py, pz, direction(px, py, pz, nx, ny, nz, lights, i), lights, i, views, maps)
    return out


@jit
def light_direction(px, py, pz, nx, ny, nz, lights, i):
    """N.L of light i at p with normal n, as `illuminate` computes it (unit
    normal, unit direction to the light)."""
    nx, ny, nz, _ = md.unit(nx, ny, nz)
    if lights[i, tb.L_TYPE] == tb.DIRECTIONAL:
        lx = -lights[i, tb.L_DIRECTION] + px * 0.0
        ly = -lights[i, tb.L_DIRECTION + 1] + px * 0.0
        lz = -lights[i, tb.L_DIRECTION + 2] + px * 0.0
    else:
        lx, ly, lz, _ = md.unit(lights[i, tb.L_POSITION] - px, lights[i, tb.L_POSITION + 1] - py,
                                lights[i, tb.L_POSITION + 2] - pz)
    return nx * lx + ny * ly + nz * lz
