"""Self-crossing faces are rejected; simple faces are covered exactly once.

Against an exact computation (integers and `Fraction`s, written here from
the definitions): a polygon whose boundary has two non-adjacent edges
properly crossing must be rejected, naming the face; a polygon whose
non-adjacent edges do not meet at all must be accepted, and its
triangulation must cover every sample point inside it exactly once and
every point outside it never (for a simple polygon the even-odd and nonzero
rules agree, so "inside" is unambiguous).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.geometry import polygon_crossings as pc
from rasterizer.geometry.assemble import pack_faces
from rasterizer.geometry.triangulate import triangulate


def orient(a, b, c) -> int:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def edges_meet(a, b, c, d) -> bool:
    """Closed segments a-b and c-d share a point (exact, integers)."""
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True

    def on(p, q, r):  # r on segment p-q, given collinear
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return ((o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d)) or (o3 == 0 and on(c, d, a))
            or (o4 == 0 and on(c, d, b)))


def classify(poly) -> str:
    """'crossing' (two non-adjacent edges cross properly), 'simple' (no two
    non-adjacent edges meet, no zero-length edge) or 'touching' (the rest)."""
    k = len(poly)
    if any(poly[i] == poly[(i + 1) % k] for i in range(k)):
        return "touching"
    seen_contact = False
    for i in range(k):
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue
            a, b, c, d = poly[i], poly[(i + 1) % k], poly[j], poly[(j + 1) % k]
            o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
            if o1 * o2 < 0 and o3 * o4 < 0:
                return "crossing"
            seen_contact |= edges_meet(a, b, c, d)
    # Adjacent edges folding back onto each other also make a contact.
    for i in range(k):
        a, b, c = poly[i - 1], poly[i], poly[(i + 1) % k]
        if orient(a, b, c) == 0 and (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0:
            seen_contact = True
    return "touching" if seen_contact else "simple"


def inside_even_odd(poly, p) -> bool:
    """Crossing-number test with exact rationals (p never lies on an edge here)."""
    k = len(poly)
    inside = False
    for i in range(k):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % k]
        if (y0 > p[1]) != (y1 > p[1]):
            x = x0 + (p[1] - y0) * Fraction(x1 - x0, y1 - y0)
            if x > p[0]:
                inside = not inside
    return inside


def in_triangle(a, b, c, p) -> bool:
    o = (orient(a, b, p), orient(b, c, p), orient(c, a, p))
    return all(v > 0 for v in o) or all(v < 0 for v in o)


def embed(poly, slope):
    """The 2D polygon on the plane z = a u + b v (exact in float64 for small integers)."""
    a, b = slope
    return np.array([[u, v, a * u + b * v] for u, v in poly], dtype=np.float64)


point = st.tuples(st.integers(0, 7), st.integers(0, 7))
polygon = st.lists(point, min_size=4, max_size=9)
slope = st.tuples(st.integers(-3, 3), st.integers(-3, 3))


@st.composite
def star_shaped(draw):
    """Grid points in angular order around an off-grid centre: a simple
    (often concave) polygon unless two points share an angle."""
    import math

    pts = draw(st.lists(point, min_size=4, max_size=10, unique=True))
    cx, cy = Fraction(7, 2) + Fraction(1, 7), Fraction(7, 2) + Fraction(1, 5)
    return sorted(pts, key=lambda p: math.atan2(p[1] - cy, p[0] - cx))


SAMPLES = [(Fraction(2 * i + 1, 4) + Fraction(1, 97), Fraction(2 * j + 1, 4) + Fraction(1, 89))
           for i in range(16) for j in range(16)]


@given(poly=polygon, plane=slope)
def test_a_crossing_face_is_found_and_a_simple_face_is_not(poly, plane):
    kind = classify(poly)
    assume(kind != "touching")
    found = pc.crossing_faces(embed(poly, plane), np.arange(len(poly)), np.array([0, len(poly)]))
    assert bool(found) == (kind == "crossing"), (kind, found)
    if found:
        f, i, j = found[0]
        k = len(poly)
        assert f == 0 and 0 <= i < j < k and j - i >= 2 and not (i == 0 and j == k - 1)
        a, b, c, d = poly[i], poly[(i + 1) % k], poly[j], poly[(j + 1) % k]
        assert orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


@given(poly=polygon, plane=slope)
def test_the_sweep_for_large_faces_agrees_with_the_all_pairs_test(poly, plane):
    assume(classify(poly) != "touching")
    points = embed(poly, plane)
    small = pc._small_faces(points[None], np.array([0]))
    large = pc._large_face(points)
    assert (large is None) == (not small)
    if small:
        assert large == small[0][1:]


@given(poly=star_shaped() | polygon, plane=slope)
def test_a_simple_face_is_triangulated_into_exactly_its_inside(poly, plane):
    assume(classify(poly) == "simple")
    triangles, _ = triangulate(embed(poly, plane), np.arange(len(poly)), np.array([0, len(poly)]))
    assert len(triangles) == len(poly) - 2
    for p in SAMPLES:
        covering = sum(in_triangle(poly[a], poly[b], poly[c], p) for a, b, c in triangles)
        assert covering == (1 if inside_even_odd(poly, p) else 0), p


def test_a_large_simple_face_is_accepted_and_one_swapped_corner_is_found():
    k = 4000
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    r = 1 + 0.3 * np.sin(7 * t)
    ring = np.stack([r * np.cos(t), r * np.sin(t), np.zeros(k)], axis=1)
    offsets = np.array([0, k])
    assert pc.crossing_faces(ring, np.arange(k), offsets) == []
    swapped = np.arange(k)
    swapped[[100, 2100]] = swapped[[2100, 100]]
    found = pc.crossing_faces(ring, swapped, offsets)
    assert len(found) == 1 and found[0][0] == 0


BOWTIE = {"positions": [[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]],
          "faces": [[0, 2, 4], [0, 1, 2, 3]]}


def test_a_scene_with_a_bowtie_face_is_rejected_naming_the_object_and_the_face():
    with pytest.raises(rz.SceneError) as e:
        rz.scene_from_dict({"objects": [{"mesh": "cube"}, {"name": "bow", "mesh": BOWTIE}]})
    text = str(e.value)
    assert "objects[1].mesh.faces[1]" in text
    assert "crosses itself" in text and "corners 1-2 and 3-4" in text


def test_an_obj_with_a_pentagram_face_is_rejected_at_its_line(tmp_path):
    angles = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
    lines = [f"v {np.cos(a):.6f} {np.sin(a):.6f} 0" for a in angles]
    lines += ["f 1 2 3 4 5", "f 1 3 5 2 4"]
    path = tmp_path / "star.obj"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(rz.SceneError) as e:
        rz.scene_from_dict({"objects": [{"file": str(path), "strict": True}]}, base_dir=tmp_path)  # the scene's tree
    text = str(e.value)
    assert "star.obj:7:" in text and "crosses itself" in text
    assert "star.obj:6:" not in text
    # Read leniently (the default), the pentagram is skipped with a warning and the pentagon drawn.
    scene = rz.scene_from_dict({"objects": [{"file": str(path)}]}, base_dir=tmp_path)
    assert [w.split(": ", 1)[1] for w in scene.warnings] == [
        'skipped 1 face whose edges cross (at line 7); such a face has no inside to fill (docs/scene-format.md, '
        '"Faces")']
    assert scene.objects[0].mesh.kind == "file"


def test_weakly_simple_faces_with_a_bridge_edge_are_accepted():
    """A square with a square hole, joined by a bridge walked twice (how
    exporters write a face with a hole): edges touch but do not cross."""
    outer = [[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0]]
    inner = [[1, 1, 0], [1, 3, 0], [3, 3, 0], [3, 1, 0]]
    positions = outer + inner
    face = [0, 1, 2, 3, 0, 4, 5, 6, 7, 4]
    scene = rz.scene_from_dict({"objects": [{"mesh": {"positions": positions, "faces": [face]}}]})
    assert len(scene.objects) == 1
