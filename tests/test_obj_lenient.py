"""Lenient OBJ/MTL import, strict by choice (issue 18, item 1).

Each file under tests/data/obj/ copies a quirk of a real exporter; the table
below gives what it renders as (faces, groups), the warnings a lenient read
gives (text and counts) and the errors of a strict read (`strict = true`,
`--strict`), which are the reader's messages from before the lenient mode.
"""

from __future__ import annotations

import codecs
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.cli import main
from rasterizer.scene import SceneError, load_scene, scene_from_dict
from rasterizer.scene.mtl import parse_mtl, read_mtl
from rasterizer.scene.obj import parse_obj, read_obj
from rasterizer.scene.wavefront import MAX_LINE_BYTES, as_utf8, sniff_encoding, split_lines

DATA = Path(__file__).parent / "data" / "obj"
QUAD = ((0, 1, 2, 3),)

# file: (faces, groups, lenient warnings without the "path: " prefix, strict errors without "path:")
CASES = {
    "two_vertex_faces.obj": (
        QUAD, (None,),
        ["skipped 4 faces with fewer than 3 vertices (first at line 8)"],
        [f"{n}: face with 2 vertices: expected 3 or more" for n in (8, 9, 10, 11)],
    ),
    "line_elements.obj": (
        QUAD, (None,),
        ["skipped 2 line elements (l) (first at line 13); lines are not drawn",
         "skipped 3 point elements (p) (first at line 15); points are not drawn"],
        None,  # standard OBJ: read in strict mode too, with the same warnings
    ),
    "curv.obj": (
        QUAD, (None,),
        ["skipped 6 free-form curve and surface statements: vp, cstype, deg, curv, parm, ... (first at line 6); "
         "only polygons are drawn"],
        None,
    ),
    "unknown_statements.obj": (
        QUAD, (None,),
        ["skipped 5 unknown statements: 'vc', 'Kd' (first at line 5)"],
        [f"{n}: unknown statement 'vc'" for n in (5, 6, 7, 8)] + ["9: unknown statement 'Kd'"],
    ),
    "bad_indices.obj": (
        ((0, 1, 2), (0, 2, 3)), (None, None),
        ["skipped 1 face with a vertex index out of range (at line 7)",
         "skipped 1 face with vertex index 0 (at line 8); OBJ indices start at 1 (or count back from -1)"],
        ["7: vertex index 7 out of range (4 vertices defined)",
         "8: vertex index 0: OBJ indices start at 1 (or count back from -1)"],
    ),
    "vertex_colours.obj": (QUAD, (None,), [], None),  # used as the diffuse colour: tests/test_vertex_colours.py
    "bom_crlf.obj": (QUAD, (None,), [], None),
    "crlf.obj": (((0, 1, 2), (0, 2, 3)), ("Box001", "Box001"), [], None),
    "utf16_le.obj": (QUAD, ("pi\u00e8ce",), [], None),
    "utf16_be.obj": (QUAD, ("pi\u00e8ce",), [], None),
    "utf16_le_nobom.obj": (QUAD, ("pi\u00e8ce",), [], None),
    "latin1.obj": (QUAD, ("fa\u00e7ade",), [], None),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_exporter_quirks_lenient_and_strict(name):
    path = DATA / name
    faces, groups, warnings, errors = CASES[name]
    data = read_obj(path)
    assert data.faces == faces and data.face_group == groups
    assert len(data.positions) == (5 if name == "two_vertex_faces.obj" else 4)
    assert list(data.warnings) == [f"{path}: {w}" for w in warnings]
    if errors is None:
        strict = read_obj(path, strict=True)
        assert strict.faces == faces and strict.warnings == data.warnings
    else:
        with pytest.raises(SceneError) as info:
            read_obj(path, strict=True)
        assert info.value.errors == [f"{path}:{e}" for e in errors]


def test_the_counts_of_a_warning_are_per_kind_and_per_file():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n" + "f 1 2\n" * 12 + "f 1 2 3\n" + "l 1 2\n" * 3 + "f 1\n"
    data = parse_obj(text, "model.obj")
    assert data.warnings == (
        "model.obj: skipped 13 faces with fewer than 3 vertices (first at line 4)",
        "model.obj: skipped 3 line elements (l) (first at line 17); lines are not drawn",
    )
    assert data.skipped_lines == 16 and not data.strict_ok
    with pytest.raises(SceneError) as info:
        parse_obj(text, "model.obj", strict=True)
    assert len(info.value.errors) == 13  # each face a line; `l` is no error


def test_a_skipped_vertex_keeps_its_place():
    """A bad `v` line keeps its slot, so negative (and later positive)
    indices still name the vertices the file meant; faces using it go too."""
    text = "v 0 0 0\nv 1 0 0\nv 0 0 nan\nv 0 1 0\nv 1 1 0\nf -5 -4 -2\nf 2 5 4\nf 1 2 3\nvn 0 0 1\nvn x 0 0\n" \
           "f 1//1 2//1 4//1\nf 2//2 5//2 4//2\n"
    data = parse_obj(text, "m.obj")
    # Vertices 1, 2, 4, 5 of the file are kept as 0..3.
    np.testing.assert_array_equal(data.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    assert data.faces == ((0, 1, 2), (1, 3, 2), (0, 1, 2), (1, 3, 2))
    assert data.normals is None  # the last face's normal was skipped: computed
    assert data.warnings == (
        "m.obj: skipped 1 vertex with bad coordinates (at line 3); faces using a skipped vertex are skipped too",
        "m.obj: skipped 1 face using a skipped vertex (at line 8)",
        "m.obj: skipped 1 normal with bad numbers (at line 10); faces using a skipped normal get computed normals",
        "m.obj: ignored the normals of 1 face with a bad normal index (at line 12); their normals are computed "
        "instead",
    )


def test_bad_texture_coordinate_indices_keep_the_face():
    data = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/9 3/1\nf 1/x 2/1 3/1\n", "m.obj")
    assert data.faces == ((0, 1, 2), (0, 1, 2))
    assert data.warnings == ("m.obj: ignored the texture coordinates of 2 faces with a bad texture coordinate "
                             "index (first at line 5); texture coordinates are not used",)


def test_crossing_faces_are_skipped():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 4 2 3\nf 1 2 4 3\n"
    data = parse_obj(text, "m.obj")
    assert data.faces == ((0, 1, 3, 2),)
    assert data.warnings == ('m.obj: skipped 1 face whose edges cross (at line 5); such a face has no inside to '
                             'fill (docs/scene-format.md, "Faces")',)
    with pytest.raises(SceneError, match="crosses itself"):
        parse_obj(text, "m.obj", strict=True)


def test_an_overlong_vertex_line_is_skipped_and_keeps_its_place(tmp_path):
    p = tmp_path / "long.obj"
    p.write_text("v 0 0 0\nv " + "1 " * (MAX_LINE_BYTES // 2) + "\nv 1 0 0\nv 0 1 0\nf 1 3 4\nf 1 2 3\n")
    data = read_obj(p)
    assert data.faces == ((0, 1, 2),) and len(data.positions) == 3
    assert data.warnings == (
        f"{p}: skipped 1 line over 1 MiB (at line 2); the limit for a line or statement",
        f"{p}: skipped 1 face using a skipped vertex (at line 6)",
    )
    with pytest.raises(SceneError, match="over the limit of 1048576 bytes"):
        read_obj(p, strict=True)


def test_free_form_call_and_quiet_statements():
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\ns 1\nmg 1\nlod 3\nbevel on\nshadow_obj x.obj\nusemap tex\n"
            "call other.obj\ncsh ls\nsurf 0 1 0 1 1 2 3\ntrim 0 1 1\nhole 0 1 2\nend\nf 1 2 3\n")
    data = parse_obj(text, "m.obj", strict=True)
    assert data.warnings == (
        "m.obj: skipped 2 call or csh statements: call, csh (first at line 10); other files are not read and "
        "commands are not run",
        "m.obj: skipped 4 free-form curve and surface statements: surf, trim, hole, end (first at line 12); "
        "only polygons are drawn",
    )


def test_bom_in_text_and_in_the_middle_of_a_file():
    assert parse_obj("\ufeffv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", strict=True).faces == ((0, 1, 2),)
    # A BOM inside (two files concatenated) starts an unknown statement.
    data = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n\ufeffv 1 1 0\nf 1 2 3\n", "m.obj")
    assert data.warnings == ("m.obj: skipped 1 unknown statement: '\\ufeffv' (at line 4)",)


# --- encodings ---------------------------------------------------------------------


@pytest.mark.parametrize("head, codec", [
    (codecs.BOM_UTF8 + b"v 0", ("utf-8", 3)),
    (codecs.BOM_UTF16_LE + "v 0".encode("utf-16-le"), ("utf-16-le", 2)),
    (codecs.BOM_UTF16_BE + "v 0".encode("utf-16-be"), ("utf-16-be", 2)),
    (codecs.BOM_UTF32_LE + "v 0".encode("utf-32-le"), ("utf-32-le", 4)),
    ("v 0 0 0\n".encode("utf-16-le"), ("utf-16-le", 0)),
    ("v 0 0 0\n".encode("utf-16-be"), ("utf-16-be", 0)),
    (b"v 0 0 0\n", (None, 0)),
    (b"v caf\xe9\n", (None, 0)),
    (bytes(64), (None, 0)),  # all NUL: no pattern
    (bytes(range(256)) * 4, (None, 0)),  # binary: NULs on both sides
])
def test_sniff_encoding(head, codec):
    assert sniff_encoding(head) == codec


@pytest.mark.parametrize("codec", ["utf-16-le", "utf-16-be", "utf-16", "utf-32", "utf-8-sig"])
@pytest.mark.parametrize("block", [1, 3, 7, 4096])
def test_transcoding_survives_any_cut_between_blocks(codec, block):
    """However blocks cut a code unit or a surrogate pair, the lines come out whole."""
    text = "# \U0001f600 caf\u00e9\r\nv 0 0 0\rg \u0416\u00e8\nf 1 2 3\n"
    data = text.encode(codec)
    blocks = [data[i:i + block] for i in range(0, len(data), block)]
    lines = [x for chunk in split_lines(as_utf8(iter(blocks))) for x in chunk]
    assert lines == text.splitlines()


def test_an_odd_byte_at_the_end_of_a_utf16_file_is_replaced_not_fatal():
    data = "v 0 0 0\n".encode("utf-16-le") + b"\x41"
    lines = [x for chunk in split_lines(as_utf8(iter([codecs.BOM_UTF16_LE + data]))) for x in chunk]
    assert lines == ["v 0 0 0", "\ufffd"]


def test_a_long_utf16_line_is_read_past_in_bounded_memory(tmp_path):
    import tracemalloc

    p = tmp_path / "long16.obj"
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt " + "0.5 " * 2_000_000 + "\nf 1 2 3\n"
    p.write_bytes(codecs.BOM_UTF16_LE + text.encode("utf-16-le"))  # 16 MB
    tracemalloc.start()
    try:
        data = read_obj(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert data.faces == ((0, 1, 2),)
    assert data.warnings == (f"{p}: skipped 1 line over 1 MiB (at line 4); the limit for a line or statement",)
    assert peak < 12 << 20  # a few blocks and their UTF-8 copies, against the 16 MB line


def test_latin1_mtl_names_reach_the_scene(tmp_path):
    for name in ("latin1.obj", "latin1.mtl"):
        shutil.copy(DATA / name, tmp_path / name)
    scene = scene_from_dict({"objects": [{"file": "latin1.obj", "strict": True}]}, base_dir=tmp_path)
    (obj,) = scene.objects
    assert obj.name == "latin1.obj:fa\u00e7ade:Mat\u00e9riau" and obj.material == "latin1.obj/Mat\u00e9riau"
    assert scene.materials["latin1.obj/Mat\u00e9riau"].diffuse == (0.8, 0.1, 0.1)


# --- MTL ---------------------------------------------------------------------------

BAD_MTL = """\
Kd 1 0 0
newmtl a
Kd 1 x 0
Kd 0.5 0.5 0.5
illum 12
Ns 5
bogus
newmtl
Kd 0 1 0
newmtl a
Kd 0 0 1
newmtl b
d 2
"""


def test_mtl_lenient_and_strict():
    data = parse_mtl(BAD_MTL, "m.mtl")
    assert list(data.materials) == ["a", "b"]
    a, b = data.materials["a"], data.materials["b"]
    assert a.diffuse == (0.5, 0.5, 0.5) and a.shininess == 5.0 and a.model == "blinn-phong"
    assert b.opacity == 1.0
    assert data.warnings == (
        "m.mtl: skipped 1 statement before any newmtl: Kd (at line 1)",
        "m.mtl: skipped 3 statements with bad values: Kd, illum, d (first at line 3); each material keeps its "
        "earlier value for it, or the default",
        "m.mtl: skipped 1 unknown statement: 'bogus' (at line 7)",
        "m.mtl: skipped 1 newmtl without a name (at line 8); the statements up to the next newmtl are skipped too",
        "m.mtl: skipped 1 material defined a second time: 'a' (at line 10); the first definition is used and the "
        "later one's statements are skipped",
    )
    with pytest.raises(SceneError) as info:
        parse_mtl(BAD_MTL, "m.mtl", strict=True)
    assert info.value.errors == [
        "m.mtl:1: Kd before any newmtl: expected newmtl NAME first",
        "m.mtl:3: Kd: expected a number, got 'x'",
        "m.mtl:5: illum: expected an integer in 0..10, got 12",
        "m.mtl:7: unknown statement 'bogus'",
        "m.mtl:8: newmtl: expected a material name",
        "m.mtl:10: material 'a' defined twice (first on line 2)",
        "m.mtl:13: d: expected a number in [0, 1], got 2",
    ]


def test_an_overlong_newmtl_does_not_give_its_statements_to_the_previous_material(tmp_path):
    p = tmp_path / "long.mtl"
    p.write_text("newmtl a\nKd 1 0 0\nnewmtl " + "b" * MAX_LINE_BYTES + "\nKd 0 0 1\n")
    data = read_mtl(p)
    assert list(data.materials) == ["a"] and data.materials["a"].diffuse == (1.0, 0.0, 0.0)


# --- scenes: the `strict` key, warnings in check and stats, nothing to draw --------


def copy_data(tmp_path, *names):
    for name in names:
        shutil.copy(DATA / name, tmp_path / name)
    return tmp_path / names[0]


def test_the_strict_key_on_file_objects(tmp_path):
    p = copy_data(tmp_path, "two_vertex_faces.obj")
    scene = scene_from_dict({"objects": [{"file": "two_vertex_faces.obj"}]}, source="s.toml", base_dir=tmp_path)
    assert scene.warnings == (f"{p}: skipped 4 faces with fewer than 3 vertices (first at line 8)",)
    assert scene_from_dict({"objects": [{"file": "two_vertex_faces.obj", "strict": False}]},
                           base_dir=tmp_path).warnings == scene.warnings
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "two_vertex_faces.obj", "strict": True}]}, base_dir=tmp_path)
    assert info.value.errors[0] == f"{p}:8: face with 2 vertices: expected 3 or more"
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"mesh": "cube", "strict": True}, {"file": "two_vertex_faces.obj",
                                                                         "strict": "yes"}]},
                        source="s.toml", base_dir=tmp_path)
    assert info.value.errors == [
        "s.toml: objects[0].strict: only used with file (it sets how an OBJ file is read); expected no strict "
        "on a mesh object",
        "s.toml: objects[1].strict: expected true or false, got the string 'yes'",
    ]


def test_strict_reads_the_mtl_strictly_too(tmp_path):
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n")
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 1 0 0\nillum x\n")
    scene = scene_from_dict({"objects": [{"file": "m.obj"}]}, base_dir=tmp_path)
    assert scene.materials["m.obj/red"].diffuse == (1.0, 0.0, 0.0)
    assert scene.warnings == (f"{tmp_path / 'm.mtl'}: skipped 1 statement with a bad value: illum (at line 3); "
                              "each material keeps its earlier value for it, or the default",)
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "m.obj", "strict": True}]}, base_dir=tmp_path)
    assert info.value.errors == [f"{tmp_path / 'm.mtl'}:3: illum: expected an integer in 0..10, got 'x'"]


def test_a_strict_read_after_a_lenient_one_of_the_same_file_is_not_served_from_the_cache(tmp_path):
    p = copy_data(tmp_path, "unknown_statements.obj")
    lenient = {"objects": [{"file": p.name}]}
    strict = {"objects": [{"file": p.name, "strict": True}]}
    assert len(scene_from_dict(lenient, base_dir=tmp_path).warnings) == 1
    with pytest.raises(SceneError):
        scene_from_dict(strict, base_dir=tmp_path)
    assert len(scene_from_dict(lenient, base_dir=tmp_path).warnings) == 1
    q = copy_data(tmp_path, "crlf.obj")
    assert scene_from_dict({"objects": [{"file": q.name, "strict": True}]}, base_dir=tmp_path).warnings == ()


def test_the_same_content_under_two_names_warns_with_each_name(tmp_path):
    a = copy_data(tmp_path, "two_vertex_faces.obj")
    b = tmp_path / "copy.obj"
    shutil.copy(a, b)
    scene = scene_from_dict({"objects": [{"file": a.name}, {"file": b.name}]}, base_dir=tmp_path)
    assert [w.split(":")[0] for w in scene.warnings] == [str(a), str(b)]


def test_a_file_with_nothing_to_draw_is_an_error_naming_it(tmp_path):
    p = copy_data(tmp_path, "nothing_to_draw.obj")
    message = (f"{p}: has no faces to draw (3 lines skipped: 1 line element (l), 1 face with fewer than 3 vertices, "
               "1 point element (p))")
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert info.value.errors == [message]
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"mesh": "cube"}, {"file": p.name, "material": "default"}]}, base_dir=tmp_path)
    assert info.value.errors == [message]
    (tmp_path / "empty.obj").write_bytes(b"")
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "empty.obj"}]}, base_dir=tmp_path)
    assert info.value.errors == [f"{tmp_path / 'empty.obj'}: has no faces to draw (no vertices and no f statements)"]


def test_obj_warnings_reach_the_render_stats(tmp_path):
    p = copy_data(tmp_path, "line_elements.obj")
    result = rz.render(load_scene(p), width=32, height=24)
    assert list(result.stats["plan"]["warnings"]) == [f"{p}: skipped 2 line elements (l) (first at line 13); lines are "
                                                "not drawn", f"{p}: skipped 3 point elements (p) (first at line 15); "
                                                "points are not drawn"]


# --- the command line --------------------------------------------------------------


@pytest.mark.parametrize("name", ["utf16_le.obj", "two_vertex_faces.obj", "bom_crlf.obj"])
def test_cli_renders_quirky_files(name, tmp_path, capsys):
    path = copy_data(tmp_path, name)
    out = tmp_path / "out.png"
    stats = tmp_path / "stats.json"
    assert main(["render", str(path), "-o", str(out), "--size", "32x24", "--stats", str(stats)]) == 0
    err = capsys.readouterr().err
    warnings = [f"warning: {path}: {w}" for w in CASES[name][2]]
    assert [line for line in err.splitlines() if line.startswith("warning: ")] == warnings
    assert json.loads(stats.read_text())["plan"]["warnings"] == [w.removeprefix("warning: ") for w in warnings]
    from rasterizer.image.png import read_png

    image, _ = read_png(out)
    assert image.shape[:2] == (24, 32) and len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 1
    covered = rz.render(load_scene(path), width=32, height=24).face >= 0
    assert 0.05 < covered.mean() < 0.95


def test_cli_strict_flag_on_check_plan_and_render(tmp_path, capsys):
    path = copy_data(tmp_path, "two_vertex_faces.obj")
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nfile = "two_vertex_faces.obj"\n[[objects]]\nmesh = "cube"\n'
                     '[[lights]]\ntype = "point"\nposition = [2, 3, 4]\n')
    first = f"{path}:8: face with 2 vertices: expected 3 or more"
    for args in (["check", str(scene)], ["plan", str(scene)], ["check", str(path)]):
        assert main(args) == 0
        captured = capsys.readouterr()
        assert f"warning: {path}: skipped 4 faces with fewer than 3 vertices (first at line 8)" in captured.err
        assert main(args + ["--strict"]) == 65
        captured = capsys.readouterr()
        assert captured.err.splitlines()[0] == first and captured.out == ""
    out = tmp_path / "o.png"
    assert main(["render", str(path), "-o", str(out), "--size", "32x24", "--strict"]) == 65
    assert capsys.readouterr().err.splitlines()[0] == first and not out.exists()
    # -D comes after --strict, so it has the last word.
    assert main(["check", str(scene), "--strict", "-D", "objects[0].strict=false"]) == 0
    capsys.readouterr()
    assert main(["check", str(DATA / "crlf.obj"), "--strict"]) == 0
