"""The scanline ET/AET engine against the reference and the z-buffer."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rasterizer.conventions import SUBPIXEL_SCALE
from rasterizer.visibility.edge_table import build_edge_table
from rasterizer.visibility.reference import triangle_coverage
from rasterizer.visibility.scanline import scanline, scanline_trace
from rasterizer.frontend.setup import setup_snapped
from rasterizer.visibility.zbuffer import zbuffer
from tests.strategies import fixed_triangle

W = H = 12
P = SUBPIXEL_SCALE


def screen_of(tris, z, width=W, height=H):
    arr = np.asarray(tris, dtype=np.int64).reshape(-1, 3, 2)
    return setup_snapped(arr[:, :, 0], arr[:, :, 1], np.asarray(z, float).reshape(-1, 3), None, None, None, width, height)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@given(tri=fixed_triangle(W))
def test_single_triangle_coverage_equals_reference(backend, tri):
    frags = scanline(screen_of([tri], np.zeros(3)), backend)
    expected = triangle_coverage([p[0] for p in tri], [p[1] for p in tri], W, H)
    np.testing.assert_array_equal(frags.covered, expected)


@given(tris=st.lists(fixed_triangle(W), min_size=1, max_size=8), data=st.data())
def test_equals_zbuffer_without_interpenetration(tris, data):
    """Constant, distinct depth per triangle: nothing interpenetrates, so the
    visible triangle is unique and face ids and depths must match exactly."""
    order = data.draw(st.permutations(list(range(len(tris)))))
    z = np.repeat((np.asarray(order, float) + 1) / (len(tris) + 1), 3)
    screen = screen_of(tris, z)
    a, b = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(a.triangle, b.triangle)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.bary, b.bary)
    assert a.stats["depth_evaluations"] <= b.stats["depth_tests"] * 2 + 2 * a.stats["spans"]


@given(tris=st.lists(fixed_triangle(W), min_size=2, max_size=8), data=st.data())
def test_equals_zbuffer_with_interpenetration(tris, data):
    """Per-vertex depths: triangles may pierce each other and overlap
    cyclically. The visible depth must equal the z-buffer's everywhere, and
    the visible triangle wherever the nearest is unambiguous."""
    z = np.asarray(data.draw(st.lists(st.floats(0.05, 0.95), min_size=3 * len(tris), max_size=3 * len(tris))))
    screen = screen_of(tris, z)
    a, b = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(a.covered, b.covered)
    np.testing.assert_allclose(a.depth[a.covered], b.depth[b.covered], rtol=0, atol=1e-12)
    clear = np.abs(a.depth - b.depth) == 0
    np.testing.assert_array_equal(a.triangle[clear], b.triangle[clear])


@given(tris=st.lists(fixed_triangle(W), min_size=1, max_size=6), data=st.data())
def test_numpy_backend_runs_the_same_engine(tris, data):
    z = np.asarray(data.draw(st.lists(st.floats(0, 1), min_size=3 * len(tris), max_size=3 * len(tris))))
    screen = screen_of(tris, z)
    a, b = scanline(screen, "numba"), scanline(screen, "numpy")
    np.testing.assert_array_equal(a.triangle, b.triangle)
    for key in ("depth_evaluations", "spans", "reused_orders", "split_spans"):
        assert a.stats[key] == b.stats[key], key


def _big_quad_layers(n, width=64, height=48):
    tris, z = [], []
    for i in range(n):
        depth = 0.9 - 0.8 * i / max(n, 1)
        a, b, c, d = (0, 0), (width * P, 0), (width * P, height * P), (0, height * P)
        tris += [(a, b, c), (a, c, d)]
        z += [depth] * 6
    return screen_of(tris, z, width, height)


def test_layers_use_coherence_not_per_pixel_depth():
    """Screen-filling layers: depth is decided per span, and the same AET
    order on every row lets rows reuse the previous decisions."""
    screen = _big_quad_layers(8)
    a, b = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(a.triangle, b.triangle)
    assert b.stats["depth_tests"] == 8 * 64 * 48
    assert a.stats["depth_evaluations"] < b.stats["depth_tests"] / 20
    assert a.stats["reused_orders"] > 0


def test_interpenetrating_pair_is_split_where_depths_cross():
    """Two triangles piercing along x = 6: left of it A is nearer, right of it B."""
    a = ((0, 0), (12 * P, 0), (0, 12 * P))
    b = ((12 * P, 0), (12 * P, 12 * P), (0, 0))
    # A's depth rises with x, B's falls: they cross inside the image.
    screen = screen_of([a, b], [0.1, 0.9, 0.1, 0.1, 0.9, 0.9])
    s, z = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(s.covered, z.covered)
    np.testing.assert_allclose(s.depth, z.depth, rtol=0, atol=1e-12)
    assert s.stats["split_spans"] > 0
    assert set(np.unique(s.triangle[s.covered])) == {0, 1}


def test_cyclic_overlap_of_three_bars():
    """Three bars each over the next and under the previous (no depth order
    exists): each pixel still shows the nearest bar, as the z-buffer says."""
    bars = []
    z = []
    for k in range(3):
        ang = 2 * np.pi * k / 3
        c, s = np.cos(ang), np.sin(ang)
        cx, cy = 16, 16
        pts = [(-14, -3), (14, -3), (14, 3), (-14, 3)]
        rot = [(int((cx + c * x - s * y) * P), int((cy + s * x + c * y) * P)) for x, y in pts]
        zs = [0.2, 0.8, 0.8, 0.2]  # each bar slopes in depth along its length
        bars += [(rot[0], rot[1], rot[2]), (rot[0], rot[2], rot[3])]
        z += [zs[0], zs[1], zs[2], zs[0], zs[2], zs[3]]
    screen = screen_of(bars, z, 32, 32)
    s, b = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(s.covered, b.covered)
    np.testing.assert_allclose(s.depth, b.depth, rtol=0, atol=1e-12)
    # All three bars are visible somewhere: the overlap really is cyclic.
    visible_bars = set(np.unique(s.triangle[s.covered]) // 2)
    assert visible_bars == {0, 1, 2}


def test_vertex_on_a_scanline_local_extrema_and_pass_through():
    """A diamond with vertices exactly on pixel-centre rows: the top vertex
    (local minimum in y) starts two edges, the bottom one ends two, the side
    vertices pass through; coverage must equal the reference."""
    c = lambda v: int(v * P)
    diamond = [(c(6.5), c(1.5)), (c(10.5), c(5.5)), (c(6.5), c(9.5)), (c(2.5), c(5.5))]
    tris = [(diamond[0], diamond[1], diamond[2]), (diamond[0], diamond[2], diamond[3])]
    s = scanline(screen_of(tris, np.zeros(6)))
    ref = sum(triangle_coverage([p[0] for p in t], [p[1] for p in t], W, H).astype(int) for t in tris)
    assert ref.max() == 1
    np.testing.assert_array_equal(s.covered, ref == 1)


def test_horizontal_edges_are_skipped_and_top_edges_filled():
    c = lambda v: int(v * P)
    square = [(c(2.5), c(2.5)), (c(8.5), c(2.5)), (c(8.5), c(8.5)), (c(2.5), c(8.5))]
    et = build_edge_table([p[0] for p in square], [p[1] for p in square], [0, 4], H)
    assert len(et) == 2  # the two horizontal edges are not in the ET
    tris = [(square[0], square[1], square[2]), (square[0], square[2], square[3])]
    s = scanline(screen_of(tris, np.zeros(6)))
    expected = np.zeros((H, W), bool)
    expected[2:8, 2:8] = True  # top row and left column in, bottom and right out
    np.testing.assert_array_equal(s.covered, expected)


def test_duplicated_vertices_and_zero_area_cover_nothing():
    tri = ((3 * P, 3 * P), (3 * P, 3 * P), (9 * P, 9 * P))
    s = scanline(screen_of([tri], np.zeros(3)))
    assert not s.covered.any()


def test_edges_crossing_exactly_on_a_scanline():
    """Two triangles whose edges cross at a pixel centre: the AET re-sorts
    there and coverage still matches the z-buffer."""
    c = lambda v: int(v * P)
    a = ((c(1.5), c(1.5)), (c(9.5), c(9.5)), (c(1.5), c(9.5)))
    b = ((c(9.5), c(1.5)), (c(9.5), c(9.5)), (c(1.5), c(9.5)))  # crosses a's hypotenuse at (5.5, 5.5)
    screen = screen_of([a, b], [0.3, 0.3, 0.3, 0.6, 0.6, 0.6])
    s, z = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(s.triangle, z.triangle)


def test_many_nested_polygons_on_one_scanline():
    tris, z = [], []
    for k in range(10):
        lo, hi = (k + 0.5) * P, (40 - k - 0.5) * P
        tris.append(((int(lo), int(lo)), (int(hi), int(lo)), (int((lo + hi) / 2), int(hi))))
        z += [0.9 - 0.08 * k] * 3  # inner ones are nearer
    screen = screen_of(tris, z, 40, 40)
    s, b = scanline(screen), zbuffer(screen)
    np.testing.assert_array_equal(s.triangle, b.triangle)
    assert s.stats["aet_max"] >= 20


def test_trace_reports_the_tables_and_decisions():
    polys = [
        [(1.0, 1.0, 0.5), (9.0, 1.0, 0.5), (9.0, 9.0, 0.5), (1.0, 9.0, 0.5)],  # a square (n-gon)
        [(4.0, 3.0, 0.2), (8.0, 6.0, 0.2), (4.0, 9.0, 0.2)],  # a nearer triangle inside it
    ]
    trace = scanline_trace(polys, rows=[3, 5], width=12, height=12)
    assert len(trace["edge_table"]) == 2 + 3  # square: 2 non-horizontal edges; triangle: 3
    row = trace["rows"][5]
    assert [e["polygon"] for e in row["aet"]] == [0, 1, 1, 0]
    cols = [e["column"] for e in row["aet"]]
    assert cols == sorted(cols)
    spans = row["spans"]
    assert [sp["polygon"] for sp in spans] == [0, 1, 0]
    assert spans[0]["decision"] == "single" and spans[0]["depth_evaluations"] == 0
    # Row 5 has the same edges in the same order as row 4: decisions reused.
    assert spans[1]["decision"] == "reused" and spans[1]["depth_evaluations"] == 0
    # Row 3 is where the triangle enters: depth of both polygons at both span ends.
    first = trace["rows"][3]["spans"]
    assert [sp["polygon"] for sp in first] == [0, 1, 0]
    assert first[1]["decision"] == "ends agree" and first[1]["depth_evaluations"] == 4
    # Leaving the nearer triangle needs depth again only if the square is not alone.
    assert first[2]["decision"] == "single"
    # The traced image is the engine's: row 5 reads square, triangle, square.
    assert trace["image"][5, 2] == 0 and trace["image"][5, 6] == 1 and trace["image"][5, 10] == -1
    assert trace["polygons"][0]["plane"][2] != 0


def test_engine_runs_as_plain_python_for_teaching(tmp_path):
    """Under NUMBA_DISABLE_JIT=1 the same engine runs as plain Python, with
    the same face ids as the jitted run."""
    import json
    import os
    import subprocess
    import sys

    import rasterizer as rz

    code = (
        "import json, rasterizer as rz\n"
        "s = rz.load_scene('scenes/spheres.toml')\n"
        "r = rz.render(s, visibility='scanline', width=45, height=12)\n"
        "print(json.dumps(r.face.tolist()))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=root, capture_output=True, text=True, check=True)
    plain = np.array(json.loads(out.stdout))
    jitted = rz.render(rz.load_scene(os.path.join(root, "scenes", "spheres.toml")), visibility="scanline",
                       width=45, height=12).face
    np.testing.assert_array_equal(plain, jitted)


def test_trace_edge_table_gives_the_seeds_x_increment():
    """Seed 003's edge-table entry: x of the upper end, the other end's y and
    the x increment per scanline, dx / dy in pixels."""
    polys = [[(4.0, 3.0, 0.2), (8.0, 6.0, 0.2), (2.0, 11.0, 0.2)]]
    trace = scanline_trace(polys, rows=[4], width=12, height=12)
    edges = {(e["x_top"], e["y_top"], e["y_bottom"]): e["dx_per_row"] for e in trace["edge_table"]}
    assert edges == {(4.0, 3.0, 6.0): pytest.approx(4 / 3), (4.0, 3.0, 11.0): pytest.approx(-2 / 8),
                     (8.0, 6.0, 11.0): pytest.approx(-6 / 5)}
