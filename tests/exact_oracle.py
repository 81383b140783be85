"""An exact oracle for coverage and visibility: rational arithmetic, no floats.

A small, slow rasterizer written from the conventions (DESIGN section 3) and
nothing else; it shares no code with `rasterizer/` (not even the snapping
helper or the reference oracle in `visibility/reference.py`), so a test that
compares the renderer with it compares two independent readings of the
same rules:

* Input: triangles with vertices in screen pixels (x right, y down), as
  ints, floats (taken at their exact binary value), strings ("7/3", "0.1")
  or `Fraction`s, and a window depth per vertex.
* Snapping: every coordinate becomes the nearest multiple of 1/256 pixel,
  ties rounded half to even (of x * 256), computed exactly.
* Samples: pixel (i, j) is sampled at its centre (i + 1/2, j + 1/2).
* Coverage: a sample strictly inside a triangle is covered; a sample exactly
  on an edge is covered only if that edge is a *top* edge (exactly
  horizontal, with the triangle's interior below it, y down) or a *left*
  edge (not horizontal, with the interior to its right). Both are decided
  here from the definition: the interior is the side of the edge's line
  where the third vertex lies. A sample on a vertex lies on two edges and
  needs both to be top or left. Zero-area triangles (after snapping) and
  triangles with a non-finite coordinate cover nothing.
* Depth: linear in screen space, z(p) = sum_k l_k(p) z_k with the exact
  rational barycentrics l_k of the snapped triangle. The visible triangle
  of a pixel is the one with the smallest depth; exact ties go to the
  earliest triangle (submission order).

Everything is `fractions.Fraction`. It is meant for images of at most a few
hundred pixels (or a small window of a larger image).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

SUBPIXELS = 256
HALF = Fraction(1, 2)


def exact(value) -> Fraction:
    """The exact rational value of an int, float, str or Fraction (NaN and inf raise)."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{value!r} has no exact rational value")
    if hasattr(value, "item"):  # a NumPy scalar
        return exact(value.item())
    return Fraction(value)


def is_finite(value) -> bool:
    try:
        exact(value)
    except (ValueError, OverflowError):
        return False
    return True


def round_half_even(q: Fraction) -> int:
    """The integer nearest q; halves go to the even neighbour."""
    floor = q.numerator // q.denominator
    rest = q - floor
    if rest > HALF or (rest == HALF and floor % 2 == 1):
        return floor + 1
    return floor


def snap(value) -> Fraction:
    """A pixel coordinate on the 1/256 grid: round half to even of x * 256, over 256."""
    return Fraction(round_half_even(exact(value) * SUBPIXELS), SUBPIXELS)


def snap_fixed(value) -> int:
    """The same, as an integer count of 1/256 pixels."""
    return round_half_even(exact(value) * SUBPIXELS)


def cross(a, b, c) -> Fraction:
    """Twice the signed area of (a, b, c): (b - a) x (c - a), on a y-down screen."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def owns_its_boundary(a, b, c) -> bool:
    """Whether samples exactly on edge a-b belong to the triangle (a, b, c).

    Top edge: exactly horizontal with the interior (c's side) below it (y
    grows downward). Left edge: not horizontal, with the interior to its
    right, i.e. at the height of c the edge's line passes left of c."""
    if a[1] == b[1]:
        return c[1] > a[1]
    x_on_line = a[0] + (c[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
    return c[0] > x_on_line


@dataclass(frozen=True)
class ExactTriangle:
    """A snapped triangle: vertices as Fractions on the 1/256 grid, depths as Fractions."""

    p: tuple  # three (x, y) pairs of Fractions, pixels
    z: tuple  # three Fractions
    area2: Fraction  # twice the signed area (0: covers nothing)
    rules: tuple = ()  # per edge: (a, b, sign of the interior, owns its boundary)

    @classmethod
    def from_input(cls, vertices, z=(0, 0, 0)) -> "ExactTriangle | None":
        """None when a coordinate is not finite (such a triangle covers nothing)."""
        flat = [c for v in vertices for c in v]
        if not all(is_finite(c) for c in flat) or not all(is_finite(d) for d in z):
            return None
        p = tuple((snap(x), snap(y)) for x, y in vertices)
        p0, p1, p2 = p
        rules = tuple(
            (a, b, 1 if cross(a, b, c) > 0 else -1, owns_its_boundary(a, b, c))
            for a, b, c in ((p0, p1, p2), (p1, p2, p0), (p2, p0, p1))
        ) if cross(*p) != 0 else ()
        return cls(p, tuple(exact(d) for d in z), cross(*p), rules)

    def edges(self):
        """(a, b, c) for each edge a-b with c the opposite vertex."""
        p0, p1, p2 = self.p
        return ((p0, p1, p2), (p1, p2, p0), (p2, p0, p1))

    def covers(self, s) -> bool:
        if self.area2 == 0:
            return False
        for a, b, sign, owns in self.rules:
            # Positive: s is on the interior's side of the line a-b (where c is).
            side = cross(a, b, s) * sign
            if side < 0 or (side == 0 and not owns):
                return False
        return True

    def depth(self, s) -> Fraction:
        p0, p1, p2 = self.p
        l0 = cross(p1, p2, s) / self.area2
        l1 = cross(p2, p0, s) / self.area2
        l2 = 1 - l0 - l1
        return l0 * self.z[0] + l1 * self.z[1] + l2 * self.z[2]

    def pixel_box(self, col0, row0, width, height):
        """Pixel columns and rows whose centres can lie in the triangle (inclusive)."""
        xs = [v[0] for v in self.p]
        ys = [v[1] for v in self.p]
        # Centres c = i + 1/2 with min <= c <= max.
        lo_c = max(col0, math.ceil(min(xs) - HALF))
        hi_c = min(col0 + width - 1, math.floor(max(xs) - HALF))
        lo_r = max(row0, math.ceil(min(ys) - HALF))
        hi_r = min(row0 + height - 1, math.floor(max(ys) - HALF))
        return lo_c, hi_c, lo_r, hi_r


def centre(col: int, row: int):
    return (col + HALF, row + HALF)


@dataclass
class ExactImage:
    """The oracle's answer on a window of pixels (row0.., col0..)."""

    ids: list  # [row][col] int, -1 where empty
    depth: list  # [row][col] Fraction or None
    count: list  # [row][col] how many triangles cover the centre
    gap: list  # [row][col] smallest non-zero |depth - visible depth| of another cover, or None
    col0: int = 0
    row0: int = 0

    def ids_array(self):
        import numpy as np

        return np.array(self.ids, dtype=np.int64).reshape(len(self.ids), -1)

    def count_array(self):
        import numpy as np

        return np.array(self.count, dtype=np.int64).reshape(len(self.count), -1)

    def depth_array(self):
        """Depths as the nearest float64 (inf where empty), for tolerant comparisons."""
        import numpy as np

        return np.array([[math.inf if d is None else float(d) for d in row] for row in self.depth]).reshape(
            len(self.depth), -1
        )

    def ambiguous_array(self, resolution: float):
        """True where another triangle's depth is within `resolution` of the
        visible one without being equal: there a finite-precision depth test
        may legitimately pick either."""
        import numpy as np

        return np.array(
            [[g is not None and g <= resolution for g in row] for row in self.gap], dtype=bool
        ).reshape(len(self.gap), -1)


def rasterize(triangles, width: int, height: int, depths=None, *, col0: int = 0, row0: int = 0) -> ExactImage:
    """Visible triangle per pixel centre of the window [col0, col0 + width) x [row0, row0 + height).

    `triangles` is a sequence of three (x, y) vertices in pixels; `depths`
    (optional) one depth per triangle or three per triangle."""
    ids = [[-1] * width for _ in range(height)]
    best = [[None] * width for _ in range(height)]
    count = [[0] * width for _ in range(height)]
    all_depths = [[[] for _ in range(width)] for _ in range(height)]
    for t, vertices in enumerate(triangles):
        z = (0, 0, 0)
        if depths is not None:
            d = depths[t]
            z = tuple(d) if isinstance(d, (list, tuple)) or hasattr(d, "__len__") else (d, d, d)
        tri = ExactTriangle.from_input(vertices, z)
        if tri is None or tri.area2 == 0:
            continue
        lo_c, hi_c, lo_r, hi_r = tri.pixel_box(col0, row0, width, height)
        for row in range(lo_r, hi_r + 1):
            for col in range(lo_c, hi_c + 1):
                s = centre(col, row)
                if not tri.covers(s):
                    continue
                d = tri.depth(s)
                r, c = row - row0, col - col0
                count[r][c] += 1
                all_depths[r][c].append(d)
                if best[r][c] is None or d < best[r][c]:  # strict: ties keep the earlier
                    best[r][c] = d
                    ids[r][c] = t
    gap = [[None] * width for _ in range(height)]
    for r in range(height):
        for c in range(width):
            if best[r][c] is None:
                continue
            others = [abs(d - best[r][c]) for d in all_depths[r][c] if d != best[r][c]]
            gap[r][c] = min(others) if others else None
    return ExactImage(ids, best, count, gap, col0, row0)


def coverage(vertices, width: int, height: int, *, col0: int = 0, row0: int = 0):
    """(H, W) bool array: the pixel centres one triangle covers."""
    return rasterize([vertices], width, height, col0=col0, row0=row0).ids_array() == 0


def from_fixed(x_fixed, y_fixed):
    """Vertices from integer 1/256-pixel coordinates (already on the grid)."""
    return [(Fraction(int(x), SUBPIXELS), Fraction(int(y), SUBPIXELS)) for x, y in zip(x_fixed, y_fixed)]
