"""The hard-case catalogue: named inputs where rasterizers go numerically wrong.

Each case is data: its input, what is checked, why it is hard, and how the
expectation is obtained -- by the exact rational oracle (`tests/exact_oracle.py`)
or by a closed form written here from the inputs. Nothing is copied from the
renderer's output. `test_hard_cases.py` runs every case on every visibility
path (z-buffer, scanline, A-buffer) and backend (Numba, NumPy) it applies to;
`precision.py` replays the coverage, depth and shading cases in float32.

    python -m tests.hard_cases.catalogue --markdown > docs/hard-cases.md

Kinds (the `kind` field) and what the runner does with them:

  screen   triangles in screen pixels (y down) with window depths, snapped and
           set up by the renderer, run through every path and backend; the
           visible triangle and depth per pixel must equal the exact oracle's
           (on `windows`, default the whole image). `pixels_in` / `pixels_out`
           / `covered` / `max_count` are hand-derived facts the oracle must
           agree with too; `max_count` is also checked on the renderer by
           rendering each triangle alone and counting.
  clip     clip-space vertices through the renderer's clipping and setup;
           the expectation is the oracle of the triangles that are finite.
  scene    a scene dict for `rasterizer.scene_from_dict`, rendered with each
           path and backend; `expect` names the check (see `SCENE_EXPECTATIONS`).
  shade    one material and light set evaluated by `shade_point` (jitted, its
           Python body on scalars and on arrays) at points with normals; the
           closed-form `expected` radiance must come out, finite.
  lobe     one leaf function of `shading.models` on crafted arguments.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from fractions import Fraction

AREAS = ("coverage", "scanline", "depth", "clipping", "shading", "transparency")

SCENE_EXPECTATIONS = {
    "oracle": "the exact oracle of the scene's screen-space triangles (orthographic 1:1 camera)",
    "covered_once": "every pixel covered, by exactly one of the renderer's own clipped screen triangles (oracle count)",
    "ray": "pixels whose centre ray (moved 0.05 px either way) clearly hits / misses the view-space triangles",
    "empty": "nothing drawn, no NaN anywhere",
    "nearest": "every pixel shows the object the closed form says is nearest",
    "rgb": "closed-form linear RGB on every pixel (premultiplied over, front to back)",
    "raises": "scene_from_dict rejects the input with a SceneError",
}


@dataclass(frozen=True)
class Case:
    name: str
    area: str  # one of AREAS
    kind: str  # screen | clip | scene | shade | lobe
    checks: str  # what is checked (one sentence)
    why: str  # why it is hard (one sentence)
    data: dict = field(default_factory=dict)

    def __post_init__(self):
        assert self.area in AREAS, self.area
        assert self.kind in ("screen", "clip", "scene", "shade", "lobe"), self.kind


CASES: list[Case] = []


def case(name, area, kind, checks, why, **data):
    CASES.append(Case(name, area, kind, checks, why, data))


def by_name(name: str) -> Case:
    for c in CASES:
        if c.name == name:
            return c
    raise KeyError(name)


S = 1 / 256  # one sub-pixel step, in pixels


def quad(a, b, c, d, diagonal="ac"):
    return [(a, b, c), (a, c, d)] if diagonal == "ac" else [(a, b, d), (b, c, d)]


# =============================================================================
# Coverage and the fill rule
# =============================================================================

SQUARE = ((0.5, 0.5), (8.5, 0.5), (8.5, 8.5), (0.5, 8.5))

case(
    "diagonal_through_centres", "coverage", "screen",
    "a square split along its main diagonal: the oracle's owner per pixel, 64 pixels, each once",
    "the shared diagonal passes exactly through 8 pixel centres, which only the fill rule assigns",
    triangles=quad(*SQUARE), width=12, height=12, covered=64, max_count=1,
    pixels_in=[(0, 0, 0), (3, 3, 0), (2, 3, 1)],
)
case(
    "anti_diagonal_through_centres", "coverage", "screen",
    "the same square split along the other diagonal: the same 64 pixels, each once",
    "the anti-diagonal runs through centres too, with the opposite slope sign (x decreasing downwards)",
    triangles=quad(*SQUARE, diagonal="bd"), width=12, height=12, covered=64, max_count=1,
)
case(
    "square_edges_on_centres", "coverage", "screen",
    "a 6x6 square with all four edges on centre rows/columns: top and left rows in, bottom and right out (36 pixels)",
    "every boundary sample is an exact edge-function zero; only the top-left rule decides",
    triangles=quad((2.5, 2.5), (8.5, 2.5), (8.5, 8.5), (2.5, 8.5)), width=12, height=12, covered=36,
    max_count=1, pixels_in=[(2, 2), (7, 7)], pixels_out=[(8, 5), (5, 8), (8, 8)],
)
case(
    "top_edge_on_centres", "coverage", "screen",
    "a horizontal top edge on row 3's centres is inside, except its right end vertex",
    "y-down screen: 'top' means the interior is below; a y-up reading would flip every sample of the row",
    triangles=[((2.5, 3.5), (12.5, 3.5), (7.5, 10.5))], width=16, height=12,
    pixels_in=[(2, 3), (11, 3)], pixels_out=[(12, 3)],
)
case(
    "bottom_edge_on_centres", "coverage", "screen",
    "a horizontal bottom edge on row 9's centres is outside, the row above inside",
    "the bottom edge's samples are exact zeros of its edge function with dx < 0",
    triangles=[((7.5, 2.5), (12.5, 9.5), (2.5, 9.5))], width=16, height=12,
    pixels_in=[(5, 8), (7, 3)], pixels_out=[(5, 9), (7, 9), (7, 2)],
)
case(
    "left_edge_vertical_on_centres", "coverage", "screen",
    "a vertical left edge on column 3's centres is inside",
    "vertical edges have dy != 0, dx == 0: the left/right test must use the interior side, not the slope",
    triangles=[((3.5, 1.5), (10.5, 6.5), (3.5, 11.5))], width=12, height=12,
    pixels_in=[(3, 2), (3, 6), (3, 10)], pixels_out=[(3, 11)],
)
case(
    "right_edge_vertical_on_centres", "coverage", "screen",
    "a vertical right edge on column 10's centres is outside, column 9 inside",
    "mirror of the left-edge case: the same zero edge value must give the opposite answer",
    triangles=[((10.5, 1.5), (10.5, 11.5), (3.5, 6.5))], width=12, height=12,
    pixels_in=[(9, 6)], pixels_out=[(10, 2), (10, 6), (10, 10)],
)
case(
    "vertex_on_centre", "coverage", "screen",
    "a top vertex on a centre is out (it is on a right edge); a left vertex on a centre is in (top and left edges)",
    "a vertex sample lies on two edges at once: both must own it",
    triangles=[((6.5, 2.5), (10.5, 9.5), (2.5, 9.5)), ((1.5, 1.5), (5.5, 1.5), (5.5, 5.5))],
    depths=[0.25, 0.5], width=12, height=12, pixels_out=[(6, 2)], pixels_in=[(1, 1, 1)],
)
case(
    "micro_triangle_around_centre", "coverage", "screen",
    "a triangle 3/256 px across around the centre of pixel (5, 5) covers that pixel only",
    "the bounding box is a single pixel and the edge values are a few units: off-by-one box rounding loses it",
    triangles=[((5.5 - S, 5.5 - S), (5.5 + 2 * S, 5.5 - S), (5.5 - S, 5.5 + 2 * S))], width=12, height=12,
    covered=1, pixels_in=[(5, 5)],
)
case(
    "micro_triangle_between_centres", "coverage", "screen",
    "a triangle 4/256 px across around a pixel corner covers nothing",
    "its box rounds to no pixel centre at all: an empty range must not wrap to a huge one",
    triangles=[((5.0 - 2 * S, 5.0 - 2 * S), (5.0 + 2 * S, 5.0), (5.0, 5.0 + 2 * S))], width=12, height=12,
    covered=0,
)
case(
    "micro_pair_sharing_edge_through_centre", "coverage", "screen",
    "two micro triangles sharing a vertical edge through a centre: the right one (for which it is a left edge) owns it",
    "a shared edge 2/256 px long through a centre: watertightness at the smallest scale",
    triangles=[((5.5, 5.5 - 2 * S), (5.5, 5.5 + 2 * S), (5.5 - 2 * S, 5.5)),
               ((5.5, 5.5 - 2 * S), (5.5 + 2 * S, 5.5), (5.5, 5.5 + 2 * S))],
    depths=[0.5, 0.5], width=12, height=12, covered=1, max_count=1, pixels_in=[(5, 5, 1)],
)
case(
    "sliver_along_centres", "coverage", "screen",
    "a sliver 1/256 px wide along the diagonal through centres: exactly the oracle's pixels",
    "edge values along the sliver are 0 or +-1 unit: any rounding or bias error shows",
    triangles=[((0.5, 0.5), (11.5, 11.5), (11.5 + S, 11.5))], width=12, height=12,
)
case(
    "sliver_pair_shared_diagonal", "coverage", "screen",
    "two slivers on either side of a diagonal through centres: its 10 inner centres once, the two end vertices by neither",
    "both slivers are thinner than the snapping step, so the partition rests only on the shared edge",
    triangles=[((0.5, 0.5), (11.5, 11.5), (11.5 + S, 11.5)), ((0.5, 0.5), (11.5, 11.5 + S), (11.5, 11.5))],
    depths=[0.5, 0.5], width=12, height=12, max_count=1, covered=10, pixels_out=[(0, 0), (11, 11)],
)
case(
    "zero_area_collinear_on_centres", "coverage", "screen",
    "three collinear vertices through centres cover nothing",
    "every sample on the line has all edge values 0: a >= test without the area check would draw the line",
    triangles=[((1.5, 1.5), (5.5, 5.5), (9.5, 9.5))], width=12, height=12, covered=0,
)
case(
    "coincident_vertices", "coverage", "screen",
    "a triangle whose three vertices are one pixel centre covers nothing",
    "area 0 and every edge function identically 0 at that centre",
    triangles=[((4.5, 4.5), (4.5, 4.5), (4.5, 4.5))], width=12, height=12, covered=0,
)
case(
    "zero_area_after_snapping", "coverage", "screen",
    "a thin float triangle over row 2's centres whose vertices snap onto one line covers nothing",
    "unsnapped it contains centres; after 1/256 snapping its area is exactly 0 (division by zero in setup)",
    triangles=[((2.0, 2.5), (10.0, 2.501), (6.0, 2.4985))], width=12, height=12, covered=0,
)
case(
    "snap_round_half_to_even", "coverage", "screen",
    "vertices at x*256 = k + 1/2 snap to even k: the rectangle covers columns 2-3, rows 2-5 (8 pixels)",
    "round-half-up or truncation moves the left edge off, or the right and top edges onto, a column/row of centres",
    triangles=quad((640.5 / 256, 640.5 / 256), (1152.5 / 256, 640.5 / 256), (1152.5 / 256, 1664.5 / 256),
                   (640.5 / 256, 1664.5 / 256)),
    width=12, height=12, covered=8, max_count=1, pixels_in=[(2, 2), (3, 5)], pixels_out=[(4, 2), (2, 6)],
)
case(
    "fan_around_centre", "coverage", "screen",
    "a closed fan of 6 triangles around pixel centre (6.5, 6.5): that centre and every other pixel covered once",
    "six edges meet at one sample; exactly one triangle's two edges there must both be top/left",
    triangles=[((6.5, 6.5), a, b) for a, b in zip(
        [(11.5, 6.5), (9.0, 10.5), (4.0, 10.5), (1.5, 6.5), (4.0, 2.5), (9.0, 2.5)],
        [(9.0, 10.5), (4.0, 10.5), (1.5, 6.5), (4.0, 2.5), (9.0, 2.5), (11.5, 6.5)])],
    width=13, height=13, max_count=1,
)
case(
    "strip_vertical_edges_on_centres", "coverage", "screen",
    "a strip of 6 triangles with vertical edges on centre columns and diagonals through centres: each pixel once",
    "shared vertical and diagonal edges through rows of centres, in both diagonal directions",
    triangles=[((1.5, 1.5), (4.5, 2.5), (4.5, 9.5)), ((1.5, 1.5), (4.5, 9.5), (1.5, 10.5)),
               ((4.5, 2.5), (7.5, 1.5), (4.5, 9.5)), ((7.5, 1.5), (7.5, 10.5), (4.5, 9.5)),
               ((7.5, 1.5), (10.5, 1.5), (10.5, 10.5)), ((7.5, 1.5), (10.5, 10.5), (7.5, 10.5))],
    width=12, height=12, max_count=1,
)
case(
    "negative_coordinates_crossing_in", "coverage", "screen",
    "a triangle from negative coordinates whose right edge x + y = 5 runs through five centres: those are out",
    "negative fixed-point values: floor (>>) versus truncation toward zero differ exactly there",
    triangles=[((-5.5, -5.5), (10.5, -5.5), (-5.5, 10.5))], width=12, height=12,
    pixels_in=[(0, 0), (1, 2), (3, 0)], pixels_out=[(2, 2), (0, 4), (4, 0)], covered=10,
)
case(
    "offscreen_triangle", "coverage", "screen",
    "a triangle entirely left of and above the image covers nothing",
    "its clamped pixel box is empty (first > last): it must not wrap or clamp onto the border pixels",
    triangles=[((-9.5, -9.5), (-0.6, -9.5), (-9.5, -0.6))], width=12, height=12, covered=0,
)
HUGE = float(1 << 19)  # pixels: 2**27 fixed-point units, the guard band's bound
case(
    "huge_fixed_point_coordinates", "coverage", "screen",
    "two triangles with vertices 2^19 px away sharing a diagonal through centres: every pixel once, owner per oracle",
    "fixed-point coordinates of 2^27: edge products near 2^56 overflow int32 (and float32's 24-bit mantissa)",
    triangles=[((4.5 - HUGE / 2, 4.5 - HUGE / 2), (4.5 + HUGE / 2, 4.5 + HUGE / 2), (4.5 + HUGE, 4.5 - HUGE / 2)),
               ((4.5 - HUGE / 2, 4.5 - HUGE / 2), (4.5 - HUGE, 4.5 + HUGE / 2), (4.5 + HUGE / 2, 4.5 + HUGE / 2))],
    depths=[0.5, 0.5], width=16, height=16, covered=256, max_count=1, pixels_in=[(4, 4, 0), (3, 4, 1)],
)
def _egcd(a, b):
    """(g, x, y) with a x + b y = g = gcd(a, b)."""
    if b == 0:
        return a, 1, 0
    g, x, y = _egcd(b, a % b)
    return g, y, x - (a // b) * y


def one_unit_edge(p0, d):
    """Fixed-point A, B = A + d (d coprime) with the edge function of A-B at
    the fixed-point sample p0 exactly 1: p0 is 1/|d| of a unit from the line,
    the smallest non-zero distance the grid allows. Also C and D, one on
    each side of the line, about as far from it as the edge is long."""
    dx, dy = d
    g, a, b = _egcd(dx, dy)  # dx a + dy b = 1
    assert g == 1, d
    # q = p0 - A must satisfy dx qy - dy qx = 1: qy = a + t dy, qx = -b + t dx.
    t = round((dx / 2 + b) / dx)
    qx, qy = -b + t * dx, a + t * dy
    ax, ay = p0[0] - qx, p0[1] - qy
    assert dx * (p0[1] - ay) - dy * (p0[0] - ax) == 1
    mx, my = ax + dx // 2, ay + dy // 2
    side = (-dy * 2 // 5, dx * 2 // 5)
    return (ax, ay), (ax + dx, ay + dy), (mx + side[0], my + side[1]), (mx - side[0], my - side[1])


def fixed_to_pixels(*pts):
    return tuple((Fraction(x, 256), Fraction(y, 256)) for x, y in pts)


_A32, _B32, _C32, _D32 = one_unit_edge((8 * 256 + 128, 8 * 256 + 128), (10246, 5889))
case(
    "edge_one_unit_from_centre", "coverage", "screen",
    "an edge 46 px long passing 1/length of a sub-pixel unit from centre (8.5, 8.5): the triangle on that side covers it, "
    "the one on the other side does not; each pixel once",
    "the edge function there is exactly 1 while its two products are ~2^26: float32 (24 bits) rounds 1 to 0 or -4",
    triangles=[fixed_to_pixels(_A32, _B32, _C32), fixed_to_pixels(_A32, _D32, _B32)], depths=[0.5, 0.5],
    width=16, height=16, pixels_in=[(8, 8, 0)], max_count=1,
)
_A64, _B64, _C64, _D64 = one_unit_edge((8 * 256 + 128, 8 * 256 + 128), (228170140, 134217727))
case(
    "guard_band_edge_one_unit_from_centre", "coverage", "screen",
    "the same construction with a 2^20 px edge (vertices at the guard band's 2^27 fixed-point bound): exact owner per pixel",
    "products of 2^55: even float64 (53 bits) rounds the edge value 1 away; int64 holds it exactly",
    triangles=[fixed_to_pixels(_A64, _B64, _C64), fixed_to_pixels(_A64, _D64, _B64)], depths=[0.5, 0.5],
    width=16, height=16, pixels_in=[(8, 8, 0)], max_count=1,
)

case(
    "nan_vertex_dropped", "coverage", "clip",
    "a clip-space triangle with a NaN coordinate draws nothing; the finite triangle beside it is exact",
    "NaN compares false everywhere: a NaN vertex can pass 'not outside' tests and reach the int64 snap",
    clip=[[-0.4375, 0.5625, 0.0, 1.0], [0.5, 0.5625, 0.0, 1.0], [-0.4375, -0.4375, 0.0, 1.0],
          [float("nan"), 0.0, 0.0, 1.0], [0.9, 0.9, 0.0, 1.0], [-0.9, 0.9, 0.0, 1.0]],
    faces=[[3, 4, 5], [0, 1, 2]], width=16, height=16,
    finite=[[(4.5, 3.5), (12.0, 3.5), (4.5, 11.5)]],
)
case(
    "inf_vertex_dropped", "coverage", "clip",
    "a clip-space triangle with an infinite w draws nothing; the finite one is exact",
    "inf * 0 = NaN in the divide; inf passes >= 0 tests",
    clip=[[-0.4375, 0.5625, 0.0, 1.0], [0.5, 0.5625, 0.0, 1.0], [-0.4375, -0.4375, 0.0, 1.0],
          [0.1, 0.2, 0.0, float("inf")], [0.9, 0.9, 0.0, 1.0], [-0.9, 0.9, 0.0, 1.0]],
    faces=[[0, 1, 2], [3, 4, 5]], width=16, height=16,
    finite=[[(4.5, 3.5), (12.0, 3.5), (4.5, 11.5)]],
)
case(
    "nan_in_scene_rejected", "coverage", "scene",
    "a NaN vertex position in an inline mesh is a SceneError at load time",
    "NaN input must be stopped where it enters, with a key path, not propagate into setup",
    scene={"objects": [{"mesh": {"positions": [[0, 0, 0], [1, float("nan"), 0], [0, 1, 0]], "faces": [[0, 1, 2]]}}]},
    expect="raises",
)


def ortho_scene(width, height, triangles_px, depth_z=None, materials=None, extra=None, mat_of=None):
    """A 1:1 orthographic scene: screen (x, y) in pixels is world (x, height - y)."""
    objects = []
    for i, tri in enumerate(triangles_px):
        z = 0.0 if depth_z is None else depth_z[i]
        objects.append({
            "mesh": {"positions": [[x, height - y, z] for x, y in tri], "faces": [[0, 1, 2]]},
            "material": (mat_of[i] if mat_of else "w"),
        })
    scene = {
        "render": {"width": width, "height": height, "background": [0, 0, 0], "output": {"encoding": "linear"}},
        "camera": {"projection": "orthographic", "position": [width / 2, height / 2, 10],
                   "look_at": [width / 2, height / 2, 0], "height": height, "near": 0.5, "far": 20},
        "materials": materials or {"w": {"model": "unlit", "diffuse": [1, 1, 1]}},
        "objects": objects,
    }
    scene.update(extra or {})
    return scene


GIANT = float(1 << 30)
case(
    "huge_world_coordinates_guard_band", "coverage", "scene",
    "a right triangle with legs on x = 4.5 and y = 3.5 and vertices 2^30 px away covers columns >= 4, rows >= 3 exactly",
    "unclipped, 2^30 px is 2^38 fixed point: products overflow int64; the guard-band clip must keep the legs exact",
    scene=ortho_scene(16, 16, [[(4.5, 3.5), (4.5 + GIANT, 3.5), (4.5, 3.5 + GIANT)]]),
    expect="oracle", screen=[[(4.5, 3.5), (4.5 + GIANT, 3.5), (4.5, 3.5 + GIANT)]], covered=12 * 13,
)


# =============================================================================
# Scanline specifics
# =============================================================================

case(
    "diamond_vertices_on_scanlines", "scanline", "screen",
    "a diamond with its vertices on centres of scanline rows, split vertically: the oracle's pixels, each once; top and bottom vertex out",
    "the top vertex starts two edges, the bottom ends two, the side vertices pass through: half-open rows count each once",
    triangles=[((6.5, 1.5), (10.5, 5.5), (6.5, 9.5)), ((6.5, 1.5), (6.5, 9.5), (2.5, 5.5))],
    width=12, height=12, max_count=1, pixels_out=[(6, 9), (6, 1)], pixels_in=[(6, 2, 0), (6, 8, 0), (2, 5, 1)],
)
case(
    "vertex_on_scanline_between_centres", "scanline", "screen",
    "triangles with vertices on scanline rows but between centres (x = k + 1/4, k + 3/4)",
    "the edge crossing on that row is at the vertex itself, where one edge ends and the next begins",
    triangles=[((3.25, 2.5), (9.75, 6.5), (2.0, 10.5)), ((9.75, 6.5), (11.25, 10.5), (2.0, 10.5))],
    depths=[0.25, 0.5], width=12, height=12, max_count=1,
)
case(
    "edges_cross_at_centre", "scanline", "screen",
    "two triangles whose hypotenuses cross exactly at centre (5.5, 5.5), different depths: the oracle's owner",
    "the active edge table must re-sort on the very row where two edges have the same crossing column",
    triangles=[((1.5, 1.5), (9.5, 9.5), (1.5, 9.5)), ((9.5, 1.5), (9.5, 9.5), (1.5, 9.5))],
    depths=[0.375, 0.625], width=12, height=12,
)
case(
    "interpenetration_tie_on_centre_column", "scanline", "screen",
    "two planes crossing exactly on column 6's centres: left of it the first, right the second, on it the earlier (first)",
    "depths are exactly equal on the crossing column; the span must be split there, and the tie broken by order",
    triangles=[((0, 0), (24, 0), (0, 24)), ((0, 0), (24, 0), (0, 24))],
    depths=[(0.25, 0.625, 0.25), (0.453125, 0.078125, 0.453125)], width=12, height=12,
    pixels_in=[(5, 3, 0), (6, 3, 0), (7, 3, 1)],
)
case(
    "interpenetration_tie_reversed_order", "scanline", "screen",
    "the same planes submitted the other way round: the crossing column now goes to the other plane",
    "only the submission order breaks the exact tie, on every path",
    triangles=[((0, 0), (24, 0), (0, 24)), ((0, 0), (24, 0), (0, 24))],
    depths=[(0.453125, 0.078125, 0.453125), (0.25, 0.625, 0.25)], width=12, height=12,
    pixels_in=[(5, 3, 1), (6, 3, 0), (7, 3, 0)],
)


def _bars():
    tris, z = [], []
    for k in range(3):
        ang = 2 * math.pi * k / 3
        c, s = math.cos(ang), math.sin(ang)
        pts = [(-7.0, -1.5), (7.0, -1.5), (7.0, 1.5), (-7.0, 1.5)]
        rot = [(round((8 + c * x - s * y) * 256) / 256, round((8 + s * x + c * y) * 256) / 256) for x, y in pts]
        tris += [(rot[0], rot[1], rot[2]), (rot[0], rot[2], rot[3])]
        z += [(0.25, 0.75, 0.75), (0.25, 0.75, 0.25)]
    return tris, z


case(
    "cyclic_overlap_three_bars", "scanline", "screen",
    "three bars, each over the next and under the previous: the oracle's nearest bar per pixel",
    "no depth order of the polygons exists; spans must be split where depths cross",
    triangles=_bars()[0], depths=_bars()[1], width=16, height=16,
)
LONG = 8000
case(
    "long_edge_8000_rows", "scanline", "screen",
    f"an edge of slope 1/1000 over {LONG} rows: the first and last 16 rows equal the oracle, incl. the tie at (9, 7994)",
    "the per-row x increment 0.001 is not a binary fraction: summed in floats it drifts off the exact tie at the far end",
    triangles=[((0.5, -1005.5), (16.5, 14994.5), (15.5, -1005.5))], width=16, height=LONG,
    windows=[(0, 0, 16, 16), (0, LONG - 16, 16, 16)], pixels_in=[(9, 7994)], pixels_out=[(8, 7994)],
)
case(
    "nested_polygons_one_scanline", "scanline", "screen",
    "ten nested triangles, inner ones nearer: the innermost covering one per pixel",
    "twenty active edges on one row, entering and leaving in nested order",
    triangles=[((k + 0.5, k + 0.5), (24 - k - 0.5, k + 0.5), (12.0, 24 - k - 0.5)) for k in range(10)],
    depths=[(9 - k + 1) / 16 for k in range(10)], width=24, height=24,
)
case(
    "spans_touching_at_centre_column", "scanline", "screen",
    "two rectangles side by side sharing the vertical edge x = 6.5 through centres: the right one owns column 6",
    "one span ends where the next begins, at a centre: [c_in, c_out) must hand the column over exactly once",
    triangles=quad((1.5, 1.5), (6.5, 1.5), (6.5, 9.5), (1.5, 9.5)) + quad((6.5, 1.5), (10.5, 1.5), (10.5, 9.5), (6.5, 9.5)),
    depths=[0.25, 0.25, 0.75, 0.75], width=12, height=12, max_count=1, pixels_in=[(6, 4, 3), (5, 4, 0)],
)

# =============================================================================
# Depth
# =============================================================================


def _plane(x, y):
    return 0.25 + x / 64 + y / 128


T0 = ((0.0, 0.0), (16.0, 0.0), (0.0, 16.0))
T1 = ((12.0, 0.0), (12.0, 12.0), (0.0, 12.0))
case(
    "coplanar_sloped_overlap", "depth", "screen",
    "two different triangles of one sloped plane overlapping: exact ties, so the earlier one wins all of the overlap",
    "equal depths computed from different vertex triples must round identically, or the overlap z-fights",
    triangles=[T0, T1], depths=[tuple(_plane(*v) for v in T0), tuple(_plane(*v) for v in T1)], width=12, height=12,
    pixels_in=[(10, 10, 1), (8, 6, 0)],
)
def _plane_fine(x, y):
    return 0.3125 + x * 3 / 2048 + y * 5 / 4096


T2 = ((-20.5, -9.25), (90.75, -3.5), (-6.0, 77.25))
T3 = ((70.25, -30.5), (9.5, 40.25), (-40.0, 2.75))
case(
    "coplanar_sloped_overlap_large", "depth", "screen",
    "two ~100-px triangles of one finely sloped plane, both covering the whole image: exact ties, the earlier one everywhere",
    "the depth numerators need ~40 bits: float64 rounds both triangles' equal depths identically, float32 does not",
    triangles=[T2, T3], depths=[tuple(_plane_fine(*v) for v in T2), tuple(_plane_fine(*v) for v in T3)],
    width=16, height=16, pixels_in=[(8, 8, 0), (15, 15, 0), (0, 0, 0)], max_count=2,
)

case(
    "identical_triangles_tie", "depth", "screen",
    "the same triangle submitted twice with equal depths: the first one everywhere",
    "a tie in every pixel; Numba's strict < and NumPy's sort must agree on 'earlier'",
    triangles=[((0.5, 0.5), (11.5, 2.5), (3.5, 11.5))] * 2, depths=[(0.25, 0.5, 0.75)] * 2, width=12, height=12,
)
TINY = 2.0 ** -40
case(
    "depths_2^-40_apart", "depth", "screen",
    "the same triangle twice, the later one nearer by 2^-40: the later one everywhere",
    "below float32's resolution (6e-8) the two depths tie and the farther, earlier triangle would win",
    triangles=[((0.5, 0.5), (11.5, 2.5), (3.5, 11.5))] * 2, depths=[0.5, 0.5 - TINY], width=12, height=12,
    pixels_in=[(4, 4, 1)],
)


def _wall(z, size, material):
    return {"mesh": {"positions": [[-size, -size, z], [size, -size, z], [size, size, z], [-size, size, z]],
                     "faces": [[0, 1, 2, 3]]}, "material": material}


def eye_scene(width, height, objects, *, fov=90.0, near=0.1, far=100.0, materials=None, extra=None):
    """Camera at the origin looking down -z (world = view space)."""
    scene = {
        "render": {"width": width, "height": height, "background": [0, 0, 0], "output": {"encoding": "linear"}},
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "up": [0, 1, 0], "fov": fov, "near": near, "far": far},
        "materials": materials or {"a": {"model": "unlit", "diffuse": [1, 0, 0]}, "b": {"model": "unlit", "diffuse": [0, 1, 0]}},
        "objects": objects,
    }
    scene.update(extra or {})
    return scene


case(
    "near_far_ratio_1e6", "depth", "scene",
    "near 1e-3, far 1e3: two walls at z = -500 and -500.25, the nearer submitted last: it is seen everywhere",
    "window depths 1 - 2e-6 apart by 1e-9: float64 resolves it, float32 (eps 6e-8 at 1) ties them",
    scene=eye_scene(16, 16, [_wall(-500.25, 2000, "a"), _wall(-500.0, 2000, "b")], near=1e-3, far=1e3),
    expect="nearest", nearest_object=1,
)
case(
    "vertices_on_near_and_far_planes", "depth", "scene",
    "a triangle from the near plane to the far plane: depth within [0, 1] and the ray-cast pixels",
    "window depth exactly 0 and 1 at the vertices; rounding in the divide can leave [0, 1]",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[-0.1, -0.1, -0.1], [0.1, -0.1, -0.1], [0.0, 100.0, -100.0]],
                                       "faces": [[0, 1, 2]]}, "material": "a"}], near=0.1, far=100.0),
    expect="ray", view_triangles=[[[-0.1, -0.1, -0.1], [0.1, -0.1, -0.1], [0.0, 100.0, -100.0]]],
)

# =============================================================================
# Clipping
# =============================================================================


def _cube(size, material="a"):
    return {"mesh": "cube", "size": size, "material": material}


case(
    "camera_inside_cube", "clipping", "scene",
    "camera off-centre inside a cube: every pixel covered, by exactly one clipped screen triangle",
    "side faces pass behind the eye: near-plane and guard-band clipping must keep shared edges bit-identical",
    scene={**eye_scene(16, 16, [_cube(4.0)]), "camera": {"position": [0.25, -0.125, 0.5], "look_at": [0.25, -0.125, -1],
                                                         "fov": 90, "near": 0.1, "far": 100}},
    expect="covered_once",
)
case(
    "camera_inside_cube_corner_view", "clipping", "scene",
    "camera inside a cube looking at a corner: three faces meet at the image centre, every pixel covered once",
    "three faces and their diagonals meet near one pixel; all of them are cut by the near plane behind the eye",
    scene={**eye_scene(16, 16, [_cube(4.0)]), "camera": {"position": [0.1, 0.05, -0.05], "look_at": [1, 1, 1],
                                                         "fov": 100, "near": 0.05, "far": 100}},
    expect="covered_once",
)
case(
    "camera_inside_sphere", "clipping", "scene",
    "camera at the centre of a tessellated sphere: every pixel covered, by exactly one clipped screen triangle",
    "hundreds of triangles, most of them straddling the near plane or behind the eye",
    scene={**eye_scene(16, 16, [{"mesh": "sphere", "subdivisions": 2, "radius": 3.0, "material": "a"}]),
           "camera": {"position": [0, 0, 0], "look_at": [0.3, 0.2, -1], "fov": 90, "near": 0.1, "far": 100}},
    expect="covered_once",
)
case(
    "camera_inside_cube_culled", "clipping", "scene",
    "the cube around the camera with back-face culling on: nothing drawn (every face is seen from behind)",
    "faces cut by the near plane must keep the facing of their source triangle, after the viewport's y flip",
    scene={**eye_scene(16, 16, [{**_cube(4.0), "cull": True}]),
           "camera": {"position": [0.25, -0.125, 0.5], "look_at": [0.25, -0.125, -1], "fov": 90, "near": 0.1, "far": 100}},
    expect="empty",
)
case(
    "vertex_behind_eye", "clipping", "scene",
    "a triangle with one vertex behind the eye: only its part in front is drawn, as a ray cast says",
    "w < 0 behind the eye: dividing before clipping would mirror the vertex across the screen",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[-1, -1, -2], [1, -1, -2], [0, 1, 5]], "faces": [[0, 1, 2]]},
                              "material": "a"}]),
    expect="ray", view_triangles=[[[-1, -1, -2], [1, -1, -2], [0, 1, 5]]],
)
case(
    "w_zero_vertex", "clipping", "scene",
    "a vertex exactly on the eye plane (w = 0): the clipped part matches a ray cast, nothing is NaN",
    "x / w with w = 0 is inf or NaN; the near plane must cut the edge before any divide",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[1, 0, 0], [-1, -1, -2], [-1, 1, -2]], "faces": [[0, 1, 2]]},
                              "material": "a"}]),
    expect="ray", view_triangles=[[[1, 0, 0], [-1, -1, -2], [-1, 1, -2]]],
)
case(
    "plane_through_the_eye", "clipping", "scene",
    "a triangle in the plane x = 0 with a vertex at the eye (w = 0) is seen edge-on: nothing drawn, no NaN",
    "its projection is the line x = 8.0 (a pixel border): zero area, with a 0/0 vertex before clipping",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[0, 0, 0], [0, 1, -2], [0, -1, -2]], "faces": [[0, 1, 2]]},
                              "material": "a"}]),
    expect="empty",
)
case(
    "vertex_on_near_plane", "clipping", "scene",
    "a vertex exactly on the near plane (z = -near): kept, depth >= 0, pixels as a ray cast says",
    "the clip distance is exactly 0: neither 'inside' nor 'outside' tests may drop or duplicate it",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[0, 0, -0.5], [-2, -2, -4], [2, -2, -4]], "faces": [[0, 1, 2]]},
                              "material": "a"}], near=0.5),
    expect="ray", view_triangles=[[[0, 0, -0.5], [-2, -2, -4], [2, -2, -4]]],
)
case(
    "quad_across_near_plane", "clipping", "scene",
    "a ground quad crossing the near plane, split by a diagonal: no pixel twice, the ray-cast pixels",
    "both halves are clipped separately; their new vertices on the shared diagonal must be identical",
    scene=eye_scene(16, 16, [{"mesh": {"positions": [[-3, -1, 2], [3, -1, 2], [3, -1, -6], [-3, -1, -6]],
                                       "faces": [[0, 1, 2, 3]]}, "material": "a"}], near=0.2),
    expect="ray", view_triangles=[[[-3, -1, 2], [3, -1, 2], [3, -1, -6]], [[-3, -1, 2], [3, -1, -6], [-3, -1, -6]]],
    max_count=1,
)
case(
    "beyond_far_plane", "clipping", "scene",
    "a wall beyond the far plane draws nothing",
    "window depth > 1 for every vertex: rejected by the far plane, not by a depth test against 'inf'",
    scene=eye_scene(16, 16, [_wall(-150.0, 500, "a")], far=100.0), expect="empty",
)

# =============================================================================
# Shading (closed forms; view space, eye at the origin)
# =============================================================================

LIT_MODELS = ["lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance"]
KA, KD, KS, GA = 0.25, 0.5, 0.75, 0.5  # material ambient, diffuse, specular; global ambient


def mat(model, shininess=10.0, emission=0.0):
    return {"model": model, "ambient": [KA] * 3, "diffuse": [KD] * 3, "specular": [KS] * 3,
            "shininess": shininess, "emission": [emission] * 3}


def rgb(v):
    return [v, v, v]


case(
    "zero_normal", "shading", "shade",
    "a zero normal gets emission + ambient only: e + ka Ga, for every lit model",
    "normalizing (0, 0, 0) divides 0 by 0: a guard that flushes to zero in float32 gives NaN",
    models=LIT_MODELS, material=mat("lambert", emission=0.125), lights=[{"type": "point", "position": [0, 0, 0]}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 0.0)], ambient=GA, expected=[rgb(0.125 + KA * GA)],
)
case(
    "tiny_normal_1e-200", "shading", "shade",
    "a normal (0, 0, 1e-200) -- tiny, but a direction -- lit head-on: ka Ga + kd, as with (0, 0, 1)",
    "its squared length underflows to 0: a guard max(sqrt(n.n), 1e-300) then scales it by 1e300 instead of 1e200",
    models=["lambert"], material=mat("lambert"), lights=[{"type": "point", "position": [0, 0, 0]}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 1e-200)], ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "light_1e-200_from_point", "shading", "shade",
    "a point light 1e-200 above the shaded point, along its normal: ka Ga + kd (N.L = 1, attenuation 1)",
    "|L|^2 underflows: L normalized by the 1e-300 floor comes out 1e100 long, and so does N.L",
    models=["lambert"], material=mat("lambert"), lights=[{"type": "point", "position": [0, 1e-200, 0]}],
    points=[(0.0, 0.0, 0.0)], normals=[(0.0, 1.0, 0.0)], ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "spot_1e-200_from_point", "shading", "shade",
    "a spot light 1e-200 above the point, aimed at it (exponent 128): factor 1, so ka Ga + kd",
    "the same underflow makes cos = -L.D about 1e100, and its 128th power inf (then inf * 0 = NaN)",
    models=["lambert"], material=mat("lambert"),
    lights=[{"type": "spot", "position": [0, 1e-200, 0], "direction": [0, -1, 0], "cutoff": 30, "exponent": 128}],
    points=[(0.0, 0.0, 0.0)], normals=[(0.0, 1.0, 0.0)], ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "light_opposite_view", "shading", "shade",
    "L = -V (light straight behind the point), N toward the light: ka Ga + kd, no highlight",
    "the halfway vector L + V is exactly zero (0/0), and Phong's R.V = -1",
    models=LIT_MODELS, material=mat("lambert"), lights=[{"type": "point", "position": [0, 0, -4]}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, -1.0)], ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "grazing_light_shininess_zero", "shading", "shade",
    "N.L = 0 exactly with shininess 0: ka Ga only, no specular",
    "pow(0, 0) = 1: without the N.L > 0 gate the whole specular colour appears at the terminator",
    models=LIT_MODELS, material=mat("lambert", shininess=0.0), lights=[{"type": "point", "position": [5, 0, -2]}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA)],
)
case(
    "huge_shininess_peak", "shading", "shade",
    "shininess 1e300 with N = L = V: the highlight is exactly ks (lobe 1)",
    "pow(1, 1e300) must be 1, and 1 must not become 1 + ulp before the pow",
    models=["phong", "blinn-phong"], material=mat("lambert", shininess=1e300),
    lights=[{"type": "point", "position": [0, 0, 0]}], points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 1.0)],
    ambient=GA, expected=[rgb(KA * GA + KD + KS)],
)
case(
    "huge_shininess_off_peak", "shading", "shade",
    "shininess 1e300 with the normal 1e-3 rad off: the highlight underflows to exactly 0",
    "cos(1e-3)^1e300 underflows; with a base a hair above 1 it would overflow to inf instead",
    models=["phong", "blinn-phong"], material=mat("lambert", shininess=1e300),
    lights=[{"type": "point", "position": [0, 0, 0]}], points=[(0.0, 0.0, -2.0)],
    normals=[(0.0, math.sin(1e-3), math.cos(1e-3))], ambient=GA, expected=[rgb(KA * GA + KD * math.cos(1e-3))],
    rtol=1e-12,
)
case(
    "tiny_shininess", "shading", "shade",
    "shininess 1e-300 off the mirror direction: the Phong lobe is 1 to within 1e-12, so ka Ga + kd cos + ks",
    "pow(x, 1e-300) for x in (0, 1] must be ~1, for x = 0 exactly 0: a step function hiding in pow",
    models=["phong"], material=mat("lambert", shininess=1e-300), lights=[{"type": "point", "position": [0, 0, 0]}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, math.sin(0.3), math.cos(0.3))],
    ambient=GA, expected=[rgb(KA * GA + KD * math.cos(0.3) + KS)], rtol=1e-12,
)
case(
    "light_at_surface_d_zero", "shading", "shade",
    "a point light exactly at the shaded point with attenuation 1/d^2: finite, ka Ga",
    "d = 0: 1/(a2 d^2) is 1/0 and L = (0, 0, 0)/0; both guards must hold",
    models=LIT_MODELS, material=mat("lambert"),
    lights=[{"type": "point", "position": [0.5, -0.25, -2.0], "attenuation": [0, 0, 1]}],
    points=[(0.5, -0.25, -2.0)], normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA)],
)
case(
    "point_at_the_eye", "shading", "shade",
    "point, light and eye all at the origin: ka Ga + ka Ia, no NaN",
    "V, L and H are all 0/0 at once",
    models=LIT_MODELS, material=mat("lambert"),
    lights=[{"type": "point", "position": [0, 0, 0], "ambient": [0.5, 0.5, 0.5]}],
    points=[(0.0, 0.0, 0.0)], normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA + KA * 0.5)],
)
case(
    "spot_zero_cutoff_on_axis", "shading", "shade",
    "a spot with cutoff 0 lights exactly its axis: factor cos^e = 1, so ka Ga + kd",
    "cos(0) = 1 exactly: the boundary is the only lit direction, decided by >= on equal floats",
    models=["lambert"], material=mat("lambert"),
    lights=[{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, -1], "cutoff": 0, "exponent": 5}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "spot_90_cutoff_boundary", "shading", "shade",
    "a point exactly 90 degrees off a 90-degree spot (exponent 2): factor 0 on either side of the boundary",
    "cos(90 deg) is 6e-17, not 0, in floats: the boundary sample falls 'outside'; continuity makes it harmless",
    models=["lambert"], material=mat("lambert"),
    lights=[{"type": "spot", "position": [0, 0, 0], "direction": [1, 0, 0], "cutoff": 90, "exponent": 2}],
    points=[(0.0, 0.0, -2.0)], normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA)],
)
_A_IN, _A_OUT = math.radians(30) - 1e-7, math.radians(30) + 1e-7
case(
    "spot_cutoff_just_inside_outside", "shading", "shade",
    "1e-7 rad inside a 30-degree cone: cos^4 falloff; 1e-7 rad outside: 0",
    "the cone test compares two cosines 5e-8 apart; a float32 cosine cannot tell them apart",
    models=["lambert"], material=mat("lambert"),
    lights=[{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, -1], "cutoff": 30, "exponent": 4}],
    points=[(5 * math.sin(a), 0.0, -5 * math.cos(a)) for a in (_A_IN, _A_OUT)],
    normals=[(-math.sin(a), 0.0, math.cos(a)) for a in (_A_IN, _A_OUT)], ambient=GA,
    expected=[rgb(KA * GA + KD * math.cos(_A_IN) ** 4), rgb(KA * GA)], rtol=1e-12,
)
case(
    "cook_torrance_grazing_view", "shading", "shade",
    "the viewer exactly in the tangent plane (N.V = 0), light along N: ka Ga + kd, no specular",
    "the microfacet lobe divides by 4 N.V = 0",
    models=["cook-torrance"], material=mat("lambert", shininess=20.0),
    lights=[{"type": "point", "position": [5, 0, -2]}], points=[(0.0, 0.0, -2.0)], normals=[(1.0, 0.0, 0.0)],
    ambient=GA, expected=[rgb(KA * GA + KD)],
)
case(
    "cook_torrance_grazing_light", "shading", "shade",
    "light 1e-12 above the horizon: ka Ga + kd N.L plus a specular term of order 1e-12",
    "G1(N.L) -> 0 and D, F finite: the product must go to 0, not 0 * inf",
    models=["cook-torrance", "phong-normalized", "blinn-phong-normalized"], material=mat("lambert", shininess=20.0),
    lights=[{"type": "directional", "direction": [-1, 0, -1e-12]}], points=[(0.0, 0.0, -2.0)],
    normals=[(0.0, 0.0, 1.0)], ambient=GA, expected=[rgb(KA * GA)], atol=1e-9,
)
case(
    "pow_base_above_one", "shading", "lobe",
    "Phong's lobe with R.V = 1 + 2^-52 (rounding) and shininess 1e300 is exactly 1",
    "an unclamped pow base a hair above 1 overflows to inf with a huge exponent",
    function="phong_specular", args=(0.0, 0.0, 1.0, 0.0, 0.0, 1.0 + 2.0 ** -52, 0.0, 0.0, 1.0, 1.0 + 2.0 ** -52, 1e300),
    expected=1.0,
)
case(
    "pow_base_below_zero", "shading", "lobe",
    "Blinn-Phong's lobe with N.H = -7e-16 (rounding) and shininess 0.5 is exactly 0",
    "pow of a negative base with a fractional exponent is NaN",
    function="blinn_phong_specular", args=(0.0, 0.0, 1.0, 0.6, 0.0, 0.8, 0.6, 0.0, -0.8 - 2.0 ** -50, 0.8, 0.5),
    expected=0.0,
)
case(
    "fresnel_grazing", "shading", "lobe",
    "Schlick's Fresnel at cos = 0 (grazing) is exactly 1 for F0 = 0.04",
    "F = F0 + (1 - F0)(1 - cos)^5 must reach 1, not 0.04 + 0.96 rounded below 1",
    function="schlick_fresnel", args=(0.04, 0.0), expected=1.0,
)
case(
    "fresnel_cos_hair_outside", "shading", "lobe",
    "Schlick's Fresnel at cos = 1 + 1e-16 and at cos = -1e-17 (rounding) stays F0 and 1",
    "(1 - cos)^5 of a slightly negative base; clamping keeps F within [F0, 1]",
    function="schlick_fresnel", args=[(0.04, 1.0 + 2.0 ** -52), (0.04, -1e-17)], expected=[0.04, 1.0],
)
case(
    "beckmann_at_nh_zero", "shading", "lobe",
    "Beckmann's D at N.H = 0 is exactly 0 (not 0/0)",
    "tan^2 = (1 - c^2) / c^2 divides by zero at c = 0",
    function="beckmann_d", args=(0.0, 0.5), expected=0.0,
)
case(
    "ggx_mirror_limit", "shading", "lobe",
    "GGX's D at roughness 0 (floored to 1e-3) and N.H = 1 is finite: 1 / (pi alpha^2)",
    "the mirror limit is a Dirac delta (an unfloored alpha gives 0/0), and 1 + (a^2 - 1) cancels ten digits",
    function="ggx_d", args=(1.0, 0.0), expected=1.0 / (math.pi * 1e-6), rtol=1e-9,
)

# =============================================================================
# Transparency (orthographic, unlit, screen-aligned sheets)
# =============================================================================


def sheets(alphas, colours, z, *, layers=8, order=None, background=(0, 0, 0), near=0.5, far=20.0):
    """Sheets covering pixels [0, 8) x [0, 8) of an 8x8 image (1:1 orthographic)."""
    order = list(range(len(alphas))) if order is None else order
    materials = {f"m{i}": {"model": "unlit", "diffuse": list(colours[i]), "opacity": alphas[i]} for i in range(len(alphas))}
    objects = [{"mesh": {"positions": [[0, 0, z[i]], [8, 0, z[i]], [8, 8, z[i]], [0, 8, z[i]]], "faces": [[0, 1, 2, 3]]},
                "material": f"m{i}"} for i in order]
    return {
        "render": {"width": 8, "height": 8, "background": list(background), "visibility": "abuffer", "layers": layers,
                   "output": {"encoding": "linear"}},
        "camera": {"projection": "orthographic", "position": [4, 4, 10], "look_at": [4, 4, 0], "height": 8,
                   "near": near, "far": far},
        "materials": materials,
        "objects": objects,
    }


def over_front_to_back(layers, background):
    """Closed form: sum_k T_k a_k c_k + T_n bg with T_k = prod_{j<k} (1 - a_j)."""
    out, trans = [0.0, 0.0, 0.0], 1.0
    for a, c in layers:
        out = [o + trans * a * ci for o, ci in zip(out, c)]
        trans *= 1.0 - a
    return [o + trans * b for o, b in zip(out, background)]


RED, GREEN, BLUE, WHITE = (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)
case(
    "equal_depth_translucent_sheets", "transparency", "scene",
    "two 50%/25% sheets at the same depth: the earlier-submitted one composites in front",
    "an exact depth tie between translucent fragments: the order must come from the ids, identically on both backends",
    scene=sheets([0.5, 0.25], [RED, GREEN], [0.0, 0.0]), expect="rgb",
    rgb=over_front_to_back([(0.5, RED), (0.25, GREEN)], (0, 0, 0)),
)
case(
    "equal_depth_translucent_before_opaque", "transparency", "scene",
    "a 50% sheet at the same depth as an opaque one submitted after it: it composites over the opaque one",
    "the opaque cut and a translucent fragment tie; (depth, id) order keeps the earlier translucent one",
    scene=sheets([0.5, 1.0], [RED, GREEN], [0.0, 0.0]), expect="rgb",
    rgb=over_front_to_back([(0.5, RED), (1.0, GREEN)], (0, 0, 0)),
)
case(
    "equal_depth_opaque_before_translucent", "transparency", "scene",
    "an opaque sheet submitted before a 50% one at the same depth hides it",
    "the same tie the other way: the translucent fragment is not in front of the cut",
    scene=sheets([1.0, 0.5], [GREEN, RED], [0.0, 0.0]), expect="rgb", rgb=list(GREEN),
)
case(
    "many_layers_16", "transparency", "scene",
    "sixteen 50% sheets with 16 layers: sum of 2^-(k+1) c_k plus 2^-16 of the background",
    "a long product of transmittances: every factor must be applied once, in depth order",
    scene=sheets([0.5] * 16, [(k % 2, (k // 2) % 2, (k // 4) % 2) for k in range(16)], [-k * 0.25 for k in range(16)],
                 layers=16, background=(1, 1, 1)),
    expect="rgb", rgb=over_front_to_back([(0.5, (k % 2, (k // 2) % 2, (k // 4) % 2)) for k in range(16)], (1, 1, 1)),
)
case(
    "capacity_overflow_keeps_nearest", "transparency", "scene",
    "six 50% sheets with 2 layers: the two nearest composite, 4 fragments per pixel counted as dropped",
    "a full list must drop the farthest, whatever the submission order, and say so",
    scene=sheets([0.5] * 6, [RED, GREEN, BLUE, WHITE, RED, GREEN], [-k * 0.5 for k in range(6)], layers=2,
                 order=[3, 5, 0, 4, 1, 2]),
    expect="rgb", rgb=over_front_to_back([(0.5, RED), (0.5, GREEN)], (0, 0, 0)), dropped=4 * 64, overflow_pixels=64,
)
case(
    "zero_opacity_layers", "transparency", "scene",
    "three fully transparent sheets in front of an opaque one: exactly the opaque colour",
    "alpha 0 fragments are stored and composited: T * 0 * c must add nothing and leave T exactly 1",
    scene=sheets([0.0, 0.0, 0.0, 1.0], [RED, GREEN, BLUE, (0.25, 0.5, 0.75)], [0.0, -0.5, -1.0, -1.5]),
    expect="rgb", rgb=[0.25, 0.5, 0.75],
)
case(
    "translucent_depths_2^-30_apart", "transparency", "scene",
    "two translucent sheets 2^-30 world units apart, the nearer submitted last: depth order, not id order",
    "window depths 2^-35 apart: resolved in float64, a tie (then id order) in float32",
    scene=sheets([0.5, 0.5], [RED, GREEN], [0.0, 2.0 ** -30], near=0.5, far=32.5), expect="rgb",
    rgb=over_front_to_back([(0.5, GREEN), (0.5, RED)], (0, 0, 0)),
)


# =============================================================================
# Markdown
# =============================================================================


def expectation(c: Case) -> str:
    if c.kind in ("screen", "clip"):
        return "exact oracle"
    if c.kind == "scene":
        e = c.data["expect"]
        return "exact oracle" if e in ("oracle", "covered_once") else ("ray cast" if e == "ray" else "closed form")
    return "closed form"


def markdown() -> str:
    lines = [
        "# Hard cases",
        "",
        "Numerically hard inputs the renderer is tested on, generated from `tests/hard_cases/catalogue.py`",
        "(`python -m tests.hard_cases.catalogue --markdown > docs/hard-cases.md`). Every case runs on every",
        "visibility path it applies to (z-buffer, scanline, A-buffer with every surface opaque) and on both",
        "backends (Numba, NumPy), in `tests/hard_cases/test_hard_cases.py`. Expectations are computed, never",
        "copied from the renderer: by the exact rational oracle `tests/exact_oracle.py` (1/256 snapping with",
        "round half to even, top-left rule at pixel centres, screen-linear depth, all in `fractions.Fraction`),",
        "by a ray cast for clipping, or by a closed form written in the catalogue.",
        "",
        f"{len(CASES)} cases: " + ", ".join(f"{sum(c.area == a for c in CASES)} {a}" for a in AREAS) + ".",
        "",
        "| name | area | what is checked | expectation | why it is hard |",
        "| --- | --- | --- | --- | --- |",
    ]
    def cell(s):
        return s.replace("|", "\\|")  # a literal pipe would end the table cell

    for c in CASES:
        lines.append(f"| `{c.name}` | {c.area} | {cell(c.checks)} | {expectation(c)} | {cell(c.why)} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print docs/hard-cases.md")
    args = parser.parse_args(argv)
    if args.markdown:
        from tests.hard_cases import precision

        sys.stdout.write(markdown())
        sys.stdout.write("\n" + precision.markdown_section())
    else:
        for c in CASES:
            print(f"{c.area:13s} {c.kind:7s} {c.name}")
        print(f"{len(CASES)} cases")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
