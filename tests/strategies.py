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
