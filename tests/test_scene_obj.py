"""Wavefront OBJ reading: indices, n-gons, normals, names, and line-numbered errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasterizer.geometry.polygon_crossings import crossing_polygons
from rasterizer.scene import SceneError
from rasterizer.scene.obj import MAX_ERRORS, ObjData, parse_obj, read_obj

QUAD = """\
# a unit quad
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
f 1 2 3 4
"""


def write(tmp_path, text, name="m.obj"):
    p = tmp_path / name
    p.write_text(text)
    return p


def obj_errors(text, source="m.obj"):
    with pytest.raises(SceneError) as info:
        parse_obj(text, source, strict=True)
    return info.value.errors


def test_quad_keeps_its_ngon(tmp_path):
    data = read_obj(write(tmp_path, QUAD))
    assert isinstance(data, ObjData)
    assert data.positions.dtype == np.float64 and data.positions.shape == (4, 3)
    assert np.array_equal(data.positions, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert data.faces == ((0, 1, 2, 3),)
    assert data.normals is None
    assert data.face_material == (None,) and data.face_group == (None,)


def test_corner_forms_and_negative_indices():
    text = """
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
vt 1 0
vt 0 1
vn 0 0 1
f 1/1/1 2/2/1 3/3/1
f -3//-1 -2//-1 -1//-1
f 1/1 2/2 3/3
v 1 1 0
f -4 -3 -1
"""
    data = parse_obj(text)
    assert data.faces == ((0, 1, 2), (0, 1, 2), (0, 1, 2), (0, 1, 3))
    assert data.positions.shape == (4, 3)
    # The third face has no normals, so normals cannot be per vertex.
    assert data.normals is None


def test_consistent_vertex_normals_are_kept():
    text = """
v 0 0 0
v 1 0 0
v 0 1 0
v 1 1 0
vn 0 0 1
vn 0 0 1
f 1//1 2//1 3//1
f 2//2 4//2 3//2
"""
    data = parse_obj(text)
    assert data.normals is not None and data.normals.shape == (4, 3)
    assert np.array_equal(data.normals, np.tile([0.0, 0.0, 1.0], (4, 1)))


def test_conflicting_vertex_normals_give_none():
    text = """
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vn 0 0 1
vn 1 0 0
f 1//1 2//1 3//1
f 1//2 3//2 4//2
"""
    assert parse_obj(text).normals is None


def test_unreferenced_vertex_gets_zero_normal():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\nf 1//1 2//1 3//1\n"
    data = parse_obj(text)
    assert np.array_equal(data.normals[3], [0.0, 0.0, 0.0])
    assert np.array_equal(data.normals[:3], np.tile([0.0, 0.0, 1.0], (3, 1)))


def test_groups_materials_objects_per_face():
    text = """
mtllib scene.mtl
o thing
v 0 0 0
v 1 0 0
v 0 1 0
g left side
usemtl red
f 1 2 3
g right
usemtl blue
s off
f 3 2 1
"""
    data = parse_obj(text)
    assert data.face_group == ("left side", "right")
    assert data.face_material == ("red", "blue")
    assert data.face_object == ("thing", "thing")
    assert data.mtllibs == ("scene.mtl",)


def test_standard_statements_and_comments_are_ignored():
    text = """
# comment
v 0 0 0 1.0
v 1 0 0 0.5 0.5 0.5
v 0 1 0   # trailing comment
vp 0.5
l 1 2
p 1
cstype bezier
deg 3
s 1
f 1 2 \\
  3
"""
    data = parse_obj(text)
    assert data.faces == ((0, 1, 2),)
    assert np.array_equal(data.positions[1], [1.0, 0.0, 0.0])


def test_forward_positive_references_resolve_against_final_count():
    data = parse_obj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert data.faces == ((0, 1, 2),)


def test_empty_file_is_an_empty_mesh():
    data = parse_obj("")
    assert data.positions.shape == (0, 3) and data.faces == () and data.normals is None
    assert data.skipped == () and data.warnings == ()


@pytest.mark.parametrize(
    "text, line, needle",
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "vertex index 4 out of range (3 vertices defined)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", 4, "vertex index -4 out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", 4, "index 0"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "face with 2 vertices: expected 3 or more"),
        ("v 0 0 zero\n", 1, "vertex: expected a number, got 'zero'"),
        ("v 0 0\n", 1, "vertex: expected 3 coordinates"),
        ("v 0 0 nan\n", 1, "expected a finite number"),
        ("vn 0 1\n", 1, "normal: expected 3 numbers, got 2"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", 4, "expected an integer vertex index, got 'x'"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", 4, "expected v, v/vt, v/vt/vn or v//vn"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", 4, "normal index 1 out of range (0 normals defined)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2 2/2 3/2\n", 4, "texture coordinate index 2 out of range"),
        ("bogus 1 2 3\n", 1, "unknown statement 'bogus'"),
    ],
)
def test_bad_lines(text, line, needle):
    errors = obj_errors(text)
    assert len(errors) == 1, errors
    assert errors[0].startswith(f"m.obj:{line}: "), errors
    assert needle in errors[0], errors


def test_all_bad_lines_are_collected_up_to_the_limit():
    text = "v 0 0 0\n" + "v a b c\n" * 30
    errors = obj_errors(text)
    assert len(errors) == MAX_ERRORS + 1
    assert [e.split(":")[1] for e in errors[:MAX_ERRORS]] == [str(i) for i in range(2, 2 + MAX_ERRORS)]
    assert errors[-1] == f"m.obj: ... and {30 - MAX_ERRORS} more bad lines"


def test_several_different_errors_in_one_file():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nvn x 0 0\nf 1 2 9\n"
    errors = obj_errors(text)
    assert [e.split(": ", 1)[0] for e in errors] == ["m.obj:4", "m.obj:5", "m.obj:6"]


def test_errors_are_in_line_order_across_kinds():
    # Line 2's index error is found only after the whole file is read.
    text = "v 0 0 0\nf 1 2 9\nv 1 0 0\nv 0 1 0\nv x 0 0\n"
    errors = obj_errors(text)
    assert [e.split(": ", 1)[0] for e in errors] == ["m.obj:2", "m.obj:5"]
    many = "v 0 0 0\nv 1 0 0\n" + "f 1 2 9\n" * 15 + "v q 0 0\n" * 15
    errors = obj_errors(many)
    assert len(errors) == MAX_ERRORS + 1 and errors[-1] == "m.obj: ... and 10 more bad lines"
    assert [int(e.split(":")[1]) for e in errors[:-1]] == list(range(3, 3 + MAX_ERRORS))


def test_continuation_line_errors_name_the_first_line():
    errors = obj_errors("v 0 0 0\nf 1 \\\n 2\n")
    assert errors == ["m.obj:2: face with 2 vertices: expected 3 or more"]


def test_read_obj_names_the_file_and_handles_filesystem_errors(tmp_path):
    p = write(tmp_path, "v 0 0\n", "bad.obj")
    with pytest.raises(SceneError) as info:
        read_obj(p, strict=True)
    assert info.value.errors[0].startswith(f"{p}:1: ")
    with pytest.raises(FileNotFoundError):
        read_obj(tmp_path / "missing.obj")
    with pytest.raises(SceneError, match="is a directory"):
        read_obj(tmp_path)


def test_latin1_names_are_read(tmp_path):
    p = tmp_path / "l1.obj"
    p.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl caf\xe9\nf 1 2 3\n")
    assert read_obj(p).face_material == ("caf\u00e9",)


def test_positions_are_read_only():
    data = parse_obj(QUAD)
    with pytest.raises(ValueError):
        data.positions[0, 0] = 1.0


@st.composite
def meshes(draw):
    n = draw(st.integers(min_value=3, max_value=12))
    pts = draw(st.lists(st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3), min_size=n, max_size=n))
    faces = draw(
        st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=6), min_size=0, max_size=8)
    )
    negative = draw(st.lists(st.booleans(), min_size=len(faces), max_size=len(faces)))
    return pts, faces, negative


@settings(max_examples=2 * settings.default.max_examples, deadline=None)
@given(meshes())
def test_round_trip(mesh):
    pts, faces, negative = mesh
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in pts]
    for face, neg in zip(faces, negative):
        idx = [str(i - len(pts)) if neg else str(i + 1) for i in face]
        lines.append("f " + " ".join(idx))
    positions = np.array(pts, dtype=np.float64).reshape(-1, 3)
    crossing = crossing_polygons(positions, faces)
    if crossing:
        # Random corners often make faces whose edges cross: rejected, each at its own line.
        with pytest.raises(SceneError) as e:
            parse_obj("\n".join(lines), strict=True)
        want = [f"<obj>:{len(pts) + f + 1}:" for f, _, _ in crossing][:MAX_ERRORS]
        assert [line.split(" ", 1)[0] for line in e.value.errors[:len(want)]] == want
        assert all("crosses itself" in line for line in e.value.errors[:len(want)])
        # Read leniently, those faces are skipped and the others kept, in order.
        data = parse_obj("\n".join(lines))
        bad = {f for f, _, _ in crossing}
        assert data.faces == tuple(tuple(f) for i, f in enumerate(faces) if i not in bad)
        (skip,) = data.skipped
        assert skip.count == len(bad) and skip.first_line == len(pts) + min(bad) + 1
        return
    data = parse_obj("\n".join(lines))
    assert np.array_equal(data.positions, positions)
    assert data.faces == tuple(tuple(f) for f in faces)


@settings(max_examples=4 * settings.default.max_examples, deadline=None)
@given(st.lists(st.text(alphabet=" vnftg/-0123456789.#\\xe", max_size=20), max_size=12))
def test_junk_lines_give_data_or_scene_error(lines):
    try:
        data = parse_obj("\n".join(lines), "j.obj")
    except SceneError as e:
        assert e.errors and all(line.startswith("j.obj:") for line in e.errors)
        return
    n = len(data.positions)
    assert all(len(f) >= 3 and all(0 <= i < n for i in f) for f in data.faces)


# --- n-gons, negative indices, materials and libraries (OBJ/MTL import) ------


def test_ngons_triangulate_to_n_minus_2_triangles():
    from rasterizer.geometry.build import mesh_from_polygons

    # A pentagon, a hexagon (negative indices) and a concave L-shaped hexagon.
    text = """
v 0 0 0
v 2 0 0
v 3 1 0
v 1 2 0
v -1 1 0
f 1 2 3 4 5
v 10 0 0
v 11 0 0
v 12 1 0
v 11 2 0
v 10 2 0
v 9 1 0
f -6 -5 -4 -3 -2 -1
v 20 0 0
v 22 0 0
v 22 1 0
v 21 1 0
v 21 2 0
v 20 2 0
f -6 -5 -4 -3 -2 -1
"""
    data = parse_obj(text)
    assert data.faces == ((0, 1, 2, 3, 4), (5, 6, 7, 8, 9, 10), (11, 12, 13, 14, 15, 16))
    mesh = mesh_from_polygons(data.positions, data.faces, data.normals)
    assert mesh.n_faces == 3 and len(mesh.triangles) == 3 + 4 + 4
    np.testing.assert_array_equal(np.bincount(mesh.triangle_face), [3, 4, 4])
    # The triangles tile each polygon: their areas add up (the L has area 3).
    p = data.positions
    a, b, c = (p[mesh.triangles[:, i]] for i in range(3))
    area = 0.5 * np.cross(b - a, c - a)[:, 2]
    assert np.all(area > 0)
    np.testing.assert_allclose(np.bincount(mesh.triangle_face, weights=area)[2], 3.0)


def test_negative_indices_count_back_from_each_statement():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -1 -2\nvn 0 0 1\nf -4//-1 -3//-1 -2//-1\n"
    data = parse_obj(text)
    assert data.faces == ((0, 1, 2), (1, 3, 2), (0, 1, 2))


def test_mtllib_names_and_per_face_materials_are_recorded():
    text = """
mtllib a.mtl b.mtl
v 0 0 0
v 1 0 0
v 0 1 0
f 1 2 3
usemtl red
f 1 2 3
mtllib c.mtl
usemtl glass  pane
f 1 2 3
usemtl
f 1 2 3
"""
    data = parse_obj(text)
    assert data.mtllibs == ("a.mtl", "b.mtl", "c.mtl")
    # Before any usemtl (and after an empty one) a face has no material.
    assert data.face_material == (None, "red", "glass pane", None)


def test_crlf_line_endings():
    data = parse_obj("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\ng side\r\nusemtl m\r\nf 1 2 3\r\n")
    assert data.faces == ((0, 1, 2),) and data.face_group == ("side",) and data.face_material == ("m",)


# --- reading line by line: bounded memory, bounded lines, bounded faces ---------

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def test_a_line_of_the_limit_is_read_and_one_byte_more_is_an_error(tmp_path):
    from rasterizer.scene.wavefront import MAX_LINE_BYTES

    exact = "v 0 0 0" + " " * (MAX_LINE_BYTES - 7)  # trailing spaces are whitespace
    data = read_obj(write(tmp_path, f"{exact}\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))
    assert data.faces == ((0, 1, 2),)
    p = write(tmp_path, TRIANGLE + exact + " \nf 1 2 3\n", "over.obj")
    with pytest.raises(SceneError) as info:
        read_obj(p, strict=True)
    (line,) = info.value.errors
    assert line.startswith(f"{p}:4: line of {MAX_LINE_BYTES + 1} bytes, over the limit of {MAX_LINE_BYTES} bytes")
    assert "it starts 'v 0 0 0 " in line and len(line) < 300


def test_a_20_mb_line_is_read_past_in_bounded_memory(tmp_path):
    """The line is never held: the reader keeps one block and at most a line's start."""
    import tracemalloc

    p = tmp_path / "long.obj"
    with open(p, "w") as f:
        f.write(TRIANGLE + "vt " + "0.5 " * 5_000_000 + "\r\nf 1 2 3\n\r\n# end\r")
    tracemalloc.start()
    try:
        with pytest.raises(SceneError) as info:
            read_obj(p, strict=True)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert info.value.errors == [
        f"{p}:4: line of 20000003 bytes, over the limit of 1048576 bytes (1 MiB) for a line or statement; "
        "it starts 'vt 0.5 0.5 0.5 0.5 0.5 0.5 0.5 0.5 0.5 0'..."
    ]
    assert peak < 8 << 20  # a few 1 MiB blocks, against the 20 MB line


def test_a_statement_continued_past_the_limit_is_an_error_at_its_first_line(tmp_path):
    half = "0 " * 300_000
    text = TRIANGLE + f"f 1 \\\n{half}\\\n{half}\\\n2 3\nf 1 2 3\nv x\n"
    errors = obj_errors(text)
    assert len(errors) == 2 and errors[1].startswith("m.obj:9: vertex")
    assert errors[0].startswith("m.obj:4: statement (lines 4-7) of ") and "over the limit of 1048576 bytes" in errors[0]


def test_a_face_over_the_corner_limit_is_an_error_naming_its_line():
    from rasterizer.geometry.triangulate import MAX_FACE_CORNERS

    k = MAX_FACE_CORNERS + 1
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    text = "".join(f"v {np.cos(a):.9f} {np.sin(a):.9f} 0\n" for a in t)
    errors = obj_errors(text + "f " + " ".join(str(i + 1) for i in range(k)) + "\nf 1 2 3\n")
    assert errors == [f"m.obj:{k + 1}: face with {k} vertices: over the limit of {MAX_FACE_CORNERS} corners "
                      "for a face (MAX_FACE_CORNERS)"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from([b"v", b" ", b"\\", b"\n", b"\r", b"\r\n", b"\x0c", b"\xe9", b"\xc3\xa9", b"\x85",
                                 b"\xe2\x80\xa8"]), max_size=40),
       st.lists(st.integers(1, 40), max_size=6), st.sampled_from([1, 2, 5, 100]))
def test_lines_split_from_blocks_as_splitlines_splits_each_line(pieces, cuts, limit):
    """However the blocks cut the bytes (a \\r\\n, a UTF-8 character, a long
    line), the reader gives what splitting the whole bytes at \\n, \\r\\n and
    \\r, decoding each line (UTF-8, else Latin-1) and str.splitlines would,
    with each line over `limit` bytes as an Overlong of its length."""
    from rasterizer.scene.wavefront import Overlong, split_lines

    data = b"".join(pieces)
    bounds = sorted({c for c in cuts if c < len(data)})
    blocks = [data[a:b] for a, b in zip([0] + bounds, bounds + [len(data)])] if data else []
    got = [(("long", x.length, x.continued) if isinstance(x, Overlong) else x)
           for chunk in split_lines(iter(blocks), limit) for x in chunk]
    want = []
    for raw in data.splitlines(keepends=True):
        body = raw.rstrip(b"\r\n") if raw.endswith((b"\n", b"\r")) else raw
        if len(body) > limit:
            want.append(("long", len(body), body.endswith(b"\\")))
        else:
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                text = raw.decode("latin-1")
            want.extend(text.splitlines())
    assert got == want
