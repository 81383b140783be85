"""Hypothesis strategies shared by the property tests.

Screen-space vertices live on the 1/256-pixel grid (the snapping
convention), with values exactly on pixel centres and on pixel-centre rows
and columns drawn on purpose, since that is where fill-rule ties happen.
"""

from __future__ import annotations

from hypothesis import strategies as st

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_SCALE


def fixed_coord(size_pixels: int, margin_pixels: int = 2):
    """A fixed-point coordinate in [-margin, size + margin] pixels, often a tie value."""
    lo = -margin_pixels * SUBPIXEL_SCALE
    hi = (size_pixels + margin_pixels) * SUBPIXEL_SCALE
    any_value = st.integers(lo, hi)
    on_centre = st.integers(-margin_pixels, size_pixels + margin_pixels - 1).map(
        lambda i: i * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    )
    on_corner = st.integers(-margin_pixels, size_pixels + margin_pixels).map(lambda i: i * SUBPIXEL_SCALE)
    return st.one_of(any_value, on_centre, on_corner)


def fixed_point(size_pixels: int):
    return st.tuples(fixed_coord(size_pixels), fixed_coord(size_pixels))


def fixed_triangle(size_pixels: int):
    """Three fixed-point vertices, degenerate and sliver triangles included."""
    return st.tuples(fixed_point(size_pixels), fixed_point(size_pixels), fixed_point(size_pixels))


# -- Hard screen-space input -------------------------------------------------
#
# Everything below is in integer 1/256-pixel units (the snapping grid) unless
# it says otherwise, with ties drawn on purpose: vertices on pixel centres,
# on pixel-centre rows (scanlines) and columns, edges through centres.

P = SUBPIXEL_SCALE


def centre_value(size_pixels: int, margin_pixels: int = 2):
    """A coordinate exactly on a pixel centre."""
    return st.integers(-margin_pixels, size_pixels + margin_pixels - 1).map(lambda i: i * P + PIXEL_CENTER_FIXED)


def tie_point(size_pixels: int):
    """A point on a pixel centre, on a scanline (y on a centre row), on a
    centre column, or anywhere on the grid."""
    anywhere = fixed_coord(size_pixels)
    centre = centre_value(size_pixels)
    return st.one_of(
        st.tuples(centre, centre),
        st.tuples(anywhere, centre),
        st.tuples(centre, anywhere),
        st.tuples(anywhere, anywhere),
    )


@st.composite
def sliver_triangle(draw, size_pixels: int):
    """A long thin triangle: the third vertex a few 1/256 units off the line
    through the first two (often through pixel centres)."""
    a = draw(tie_point(size_pixels))
    b = draw(tie_point(size_pixels))
    t = draw(st.sampled_from([0.0, 0.25, 0.5, 1.0, 1.5]) | st.floats(-0.5, 1.5))
    ox, oy = draw(st.integers(-3, 3)), draw(st.integers(-3, 3))
    c = (round(a[0] + t * (b[0] - a[0])) + ox, round(a[1] + t * (b[1] - a[1])) + oy)
    return (a, b, c)


@st.composite
def degenerate_triangle(draw, size_pixels: int):
    """Zero area exactly: coincident or collinear vertices on the grid."""
    a = draw(tie_point(size_pixels))
    kind = draw(st.sampled_from(["point", "pair", "collinear"]))
    if kind == "point":
        return (a, a, a)
    b = draw(tie_point(size_pixels))
    if kind == "pair":
        return tuple(draw(st.permutations([a, a, b])))
    # Collinear: c = a + k (b - a) / m with (b - a) a multiple of m.
    m = draw(st.sampled_from([1, 2, 4]))
    dx, dy = (b[0] - a[0]) // m * m, (b[1] - a[1]) // m * m
    b = (a[0] + dx, a[1] + dy)
    k = draw(st.integers(-m, 2 * m))
    return (a, b, (a[0] + k * dx // m, a[1] + k * dy // m))


@st.composite
def near_degenerate_triangle(draw, size_pixels: int):
    """One 1/256 unit away from degenerate: two vertices almost coincide, or
    the third almost on the line of the other two."""
    a, b, c = draw(degenerate_triangle(size_pixels))
    dx, dy = draw(st.sampled_from([(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1)]))
    return (a, b, (c[0] + dx, c[1] + dy))


@st.composite
def micro_triangle(draw, size_pixels: int):
    """A triangle a few 1/256 units across, next to (or around) a pixel centre."""
    cx = draw(centre_value(size_pixels, 0))
    cy = draw(centre_value(size_pixels, 0))
    offs = st.integers(-4, 4)
    return tuple((cx + draw(offs), cy + draw(offs)) for _ in range(3))


def hard_triangle(size_pixels: int):
    """Any triangle, with slivers, micro, degenerate and near-degenerate ones often."""
    return st.one_of(
        fixed_triangle(size_pixels),
        st.tuples(tie_point(size_pixels), tie_point(size_pixels), tie_point(size_pixels)),
        sliver_triangle(size_pixels),
        micro_triangle(size_pixels),
        degenerate_triangle(size_pixels),
        near_degenerate_triangle(size_pixels),
    )


def dyadic_depth(bits: int = 10):
    """A window depth k / 2**bits in (0, 1): few bits, so float64 depth is exact enough
    that ties are ties (and the exact oracle's order is the renderer's)."""
    return st.integers(1, (1 << bits) - 1).map(lambda k: k / (1 << bits))


@st.composite
def fan(draw, size_pixels: int, closed=None):
    """Triangles (c, r_i, r_i+1) around a shared centre c: consecutive ones
    share an edge. Ring angles are at least 0.1 rad apart and radii at least
    2 pixels, so snapping cannot fold a triangle over its neighbour."""
    import math

    cx = draw(st.one_of(centre_value(size_pixels, 0), st.integers(2 * P, (size_pixels - 2) * P)))
    cy = draw(st.one_of(centre_value(size_pixels, 0), st.integers(2 * P, (size_pixels - 2) * P)))
    closed = draw(st.booleans()) if closed is None else closed
    n = draw(st.integers(3, 7))
    gaps = draw(st.lists(st.floats(0.3, 2.5), min_size=n, max_size=n))
    total = sum(gaps)
    if closed and max(gaps) * 2 * math.pi / total >= math.pi - 0.2:
        closed = False  # a gap of about half a turn: the ring would not enclose c
    # Every gap below pi (so each triangle turns the same way around c), and an
    # open fan less than a full turn (so its ends do not overlap).
    scale = 2 * math.pi / total if closed else min(1.0, (2 * math.pi - 0.3) / total)
    angles = [0.0]
    for g in gaps[:-1] if closed else gaps:
        angles.append(angles[-1] + g * scale)
    start = draw(st.floats(0, 2 * math.pi))
    radii = draw(st.lists(st.floats(2.0, size_pixels * 0.8), min_size=len(angles), max_size=len(angles)))
    ring = [(round(cx + r * P * math.cos(start + a)), round(cy + r * P * math.sin(start + a))) for a, r in zip(angles, radii)]
    tris = [((cx, cy), ring[i], ring[i + 1]) for i in range(len(ring) - 1)]
    if closed:
        tris.append(((cx, cy), ring[-1], ring[0]))
    return tris


@st.composite
def strip(draw, size_pixels: int):
    """A triangle strip between two chains sharing their x coordinates: a row
    of trapezoids with vertical sides, each split along a diagonal."""
    n = draw(st.integers(2, 6))
    xs = sorted(set(draw(st.lists(st.one_of(centre_value(size_pixels, 1), fixed_coord(size_pixels, 1)), min_size=n, max_size=n))))
    if len(xs) < 2:
        xs = [xs[0], xs[0] + 3 * P]
    top, bottom = [], []
    for x in xs:
        y0 = draw(st.one_of(centre_value(size_pixels, 1), fixed_coord(size_pixels, 1)))
        h = draw(st.integers(1, size_pixels * P))
        top.append((x, y0))
        bottom.append((x, y0 + h))
    tris = []
    for i in range(len(xs) - 1):
        if draw(st.booleans()):
            tris += [(top[i], top[i + 1], bottom[i + 1]), (top[i], bottom[i + 1], bottom[i])]
        else:
            tris += [(top[i], top[i + 1], bottom[i]), (top[i + 1], bottom[i + 1], bottom[i])]
    return tris


def _hull(points):
    """Strictly convex hull (Andrew's monotone chain), counter-clockwise in y-up terms."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def turn(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


@st.composite
def convex_polygon(draw, size_pixels: int, max_vertices: int = 7):
    """A strictly convex polygon (3 or more vertices) on the grid, ties often."""
    pts = draw(st.lists(tie_point(size_pixels), min_size=3, max_size=12))
    hull = _hull(pts)
    from hypothesis import assume

    assume(len(hull) >= 3)
    return hull[:max_vertices]  # vertices of a convex polygon, in order, span a convex polygon


def fan_triangulation(polygon, apex: int = 0):
    """The fan of a convex polygon from vertex `apex`."""
    n = len(polygon)
    order = [polygon[(apex + k) % n] for k in range(n)]
    return [(order[0], order[k], order[k + 1]) for k in range(1, n - 1)]


@st.composite
def star_polygon(draw, size_pixels: int):
    """A simple polygon, star-shaped around a grid point `kernel`, usually
    concave: (vertices, kernel). Angles at least 0.35 rad apart and radii at
    least 1.5 pixels keep it simple after rounding to the grid."""
    import math

    cx = draw(centre_value(size_pixels, 0) | st.integers(4 * P, (size_pixels - 4) * P))
    cy = draw(centre_value(size_pixels, 0) | st.integers(4 * P, (size_pixels - 4) * P))
    n = draw(st.integers(4, 9))
    gaps = draw(st.lists(st.floats(0.35, 1.5), min_size=n, max_size=n))
    total = sum(gaps)
    gaps = [g * 2 * math.pi / total for g in gaps]
    if max(gaps) >= 0.9 * math.pi:
        gaps = [2 * math.pi / n] * n
    radii = draw(st.lists(st.floats(1.5, size_pixels * 0.45), min_size=n, max_size=n))
    start = draw(st.floats(0, 2 * math.pi))
    angle = start
    verts = []
    for g, r in zip(gaps, radii):
        verts.append((round(cx + r * P * math.cos(angle)), round(cy + r * P * math.sin(angle))))
        angle += g
    return verts, (cx, cy)


# -- Scenes (valid input for rasterizer.scene_from_dict) ----------------------

unit_interval = st.floats(0.0, 1.0, allow_nan=False)
colour = st.tuples(unit_interval, unit_interval, unit_interval).map(list)


@st.composite
def unit_vector(draw, allow_zero: bool = False):
    import math

    v = draw(st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3))
    n = math.sqrt(sum(c * c for c in v))
    if n < 1e-3:
        if allow_zero:
            return (0.0, 0.0, 0.0)
        v, n = (0.0, 0.0, 1.0), 1.0
    return tuple(c / n for c in v)


@st.composite
def camera(draw, projection=None):
    """A valid camera dict looking roughly at the origin from 2 to 8 units away."""
    projection = draw(st.sampled_from(["perspective", "orthographic"])) if projection is None else projection
    d = draw(unit_vector())
    if abs(d[1]) > 0.95:
        d = (d[0], 0.5, d[2] + 0.5)
    dist = draw(st.floats(2.0, 8.0))
    at = draw(st.tuples(*[st.floats(-0.5, 0.5)] * 3))
    pos = [at[i] + dist * d[i] for i in range(3)]
    near = draw(st.floats(0.05, 1.0))
    cam = {"projection": projection, "position": pos, "look_at": list(at), "up": [0, 1, 0],
           "near": near, "far": draw(st.floats(near * 20, 1000.0))}
    if projection == "perspective":
        cam["fov"] = draw(st.floats(20.0, 120.0))
    else:
        cam["height"] = draw(st.floats(1.0, 6.0))
    return cam


@st.composite
def light(draw):
    kind = draw(st.sampled_from(["point", "directional", "spot"]))
    pos = list(draw(st.tuples(*[st.floats(-6, 6)] * 3)))
    out = {"type": kind, "diffuse": draw(colour), "specular": draw(colour), "ambient": draw(colour)}
    if kind in ("point", "spot"):
        out["position"] = pos
        out["attenuation"] = draw(st.sampled_from([[1, 0, 0], [0, 0, 1], [0, 1, 0], [1, 0.1, 0.01], [0.5, 0.2, 0.3]]))
    if kind in ("directional", "spot"):
        out["direction"] = list(draw(unit_vector()))
    if kind == "spot":
        out["cutoff"] = draw(st.sampled_from([0.0, 90.0, 180.0]) | st.floats(0.0, 90.0))
        out["exponent"] = draw(st.sampled_from([0.0, 128.0]) | st.floats(0.0, 128.0))
    return out


MODELS = ("unlit", "lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance")


@st.composite
def material(draw, translucent: bool = False):
    m = {
        "model": draw(st.sampled_from(MODELS)),
        "ambient": draw(colour),
        "diffuse": draw(colour),
        "specular": draw(colour),
        "shininess": draw(st.sampled_from([0.0, 1e-9, 1.0, 1e6]) | st.floats(0.0, 200.0)),
        "emission": draw(st.sampled_from([[0, 0, 0]]) | colour),
    }
    if translucent:
        m["opacity"] = draw(st.sampled_from([0.0, 0.5, 1.0]) | st.floats(0.0, 1.0))
    return m


@st.composite
def scene_object(draw, material_names):
    kind = draw(st.sampled_from(["sphere", "cube", "plane", "triangle", "polygon"]))
    obj: dict = {}
    if kind == "sphere":
        obj = {"mesh": "sphere", "subdivisions": draw(st.integers(0, 2)), "radius": draw(st.floats(0.2, 1.5))}
    elif kind in ("cube", "plane"):
        obj = {"mesh": kind, "size": draw(st.floats(0.3, 3.0))}
    elif kind == "triangle":
        pts = draw(st.lists(st.tuples(*[st.floats(-2, 2)] * 3).map(list), min_size=3, max_size=3))
        obj = {"mesh": {"positions": pts, "faces": [[0, 1, 2]]}}
    else:
        import math

        n = draw(st.integers(4, 8))
        r = draw(st.lists(st.floats(0.3, 1.5), min_size=n, max_size=n))
        pts = [[r[k] * math.cos(2 * math.pi * k / n), r[k] * math.sin(2 * math.pi * k / n), 0.0] for k in range(n)]
        obj = {"mesh": {"positions": pts, "faces": [list(range(n))]}}
    obj["material"] = draw(st.sampled_from(material_names))
    obj["transform"] = {
        "translate": list(draw(st.tuples(*[st.floats(-1.5, 1.5)] * 3))),
        "rotate": list(draw(st.tuples(*[st.floats(-180, 180)] * 3))),
        "scale": draw(st.floats(0.3, 2.0)),
    }
    if draw(st.booleans()):
        obj["cull"] = True
    return obj


@st.composite
def scene_dict(draw, max_side: int = 32, max_objects: int = 3, translucent: bool = False, lights: bool = True):
    """A whole valid scene dict: small image (<= max_side), few objects."""
    names = [f"m{i}" for i in range(draw(st.integers(1, 3)))]
    materials = {n: draw(material(translucent)) for n in names}
    scene = {
        "render": {"width": draw(st.integers(4, max_side)), "height": draw(st.integers(4, max_side)),
                   "background": draw(colour), "output": {"encoding": "linear"}},
        "camera": draw(camera()),
        "ambient": {"color": draw(colour)},
        "materials": materials,
        "objects": draw(st.lists(scene_object(names + ["default"]), min_size=1, max_size=max_objects)),
    }
    if lights:
        scene["lights"] = draw(st.lists(light(), min_size=0, max_size=3))
    return scene
