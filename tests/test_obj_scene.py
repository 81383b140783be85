"""OBJ files in scenes: `file` objects with their MTL materials, and an OBJ rendered on its own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.cli import main
from rasterizer.scene import SceneError, load_scene, scene_from_dict
from rasterizer.scene.obj_scene import CAMERA_FOV, material_name, object_name, scene_dict_from_obj

ROOT = Path(__file__).resolve().parents[1]

# Two groups, three usemtl runs: red and blue in "left", red again in "right".
TWO_TONE = """\
mtllib two.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 2 1 0
v 3 0 0
v 3 1 0
g left
usemtl red
f 1 2 3 4
usemtl blue
f 2 5 6 3
g right
usemtl red
f -4 -2 -1 -3
"""

TWO_MTL = """\
newmtl red
Kd 1 0 0
illum 1
newmtl blue
Kd 0 0 1
Ks 1 1 1
Ns 30
illum 2
newmtl unused
Kd 0 1 0
"""


def write_model(tmp_path, obj=TWO_TONE, mtl=TWO_MTL, name="two.obj", mtl_name="two.mtl"):
    d = tmp_path / "models"
    d.mkdir(exist_ok=True)
    (d / name).write_text(obj)
    if mtl is not None:
        (d / mtl_name).write_text(mtl)
    return d / name


def scene_with(tmp_path, *objects, materials=None):
    d = {"objects": list(objects)}
    if materials is not None:
        d["materials"] = materials
    return scene_from_dict(d, source="s.toml", base_dir=tmp_path)


def scene_errors(tmp_path, *objects, materials=None):
    with pytest.raises(SceneError) as info:
        scene_with(tmp_path, *objects, materials=materials)
    return info.value.errors


def test_file_object_expands_per_group_and_material(tmp_path):
    write_model(tmp_path)
    transform = {"translate": [1, 2, 3], "rotate": [0, 30, 0]}
    scene = scene_with(tmp_path, {"file": "models/two.obj", "transform": transform, "cull": True})
    assert [o.name for o in scene.objects] == [
        "two.obj:left:red",
        "two.obj:left:blue",
        "two.obj:right:red",
    ]
    assert [o.material for o in scene.objects] == ["two.obj/red", "two.obj/blue", "two.obj/red"]
    assert object_name("two.obj", "left", "red") == "two.obj:left:red"
    assert material_name("two.obj", "red") == "two.obj/red"
    assert all(o.mesh.kind == "inline" for o in scene.objects)
    assert len({o.transform for o in scene.objects}) == 1
    assert scene.objects[0].transform.translate == (1.0, 2.0, 3.0)
    assert all(o.cull_backfaces for o in scene.objects)
    # Every MTL material is added, renamed; the mapping is OpenGL-style.
    assert set(scene.materials) == {"two.obj/red", "two.obj/blue", "two.obj/unused"}
    red, blue = scene.materials["two.obj/red"], scene.materials["two.obj/blue"]
    assert red.name == "two.obj/red" and red.model == "lambert" and red.diffuse == (1.0, 0.0, 0.0)
    assert blue.model == "blinn-phong" and blue.specular == (1.0, 1.0, 1.0) and blue.shininess == 30
    assert scene.material_of(scene.objects[1]) is blue
    assert scene.warnings == ()


def test_parts_keep_only_their_vertices(tmp_path):
    write_model(tmp_path)
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    left_red, left_blue, right_red = (o.mesh for o in scene.objects)
    np.testing.assert_array_equal(left_red.positions, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert left_red.faces == ((0, 1, 2, 3),)
    np.testing.assert_array_equal(left_blue.positions, [[1, 0, 0], [1, 1, 0], [2, 0, 0], [2, 1, 0]])
    assert left_blue.faces == ((0, 2, 3, 1),)
    # -4 -2 -1 -3 with 8 vertices: 5 7 8 6 (1-based), the n-gon kept whole.
    np.testing.assert_array_equal(right_red.positions, [[2, 0, 0], [2, 1, 0], [3, 0, 0], [3, 1, 0]])
    assert right_red.faces == ((0, 2, 3, 1),)
    for spec in (left_red, left_blue, right_red):
        assert spec.normals.shape == spec.positions.shape
        np.testing.assert_allclose(spec.normals, np.tile([0, 0, 1.0], (len(spec.positions), 1)))
        assert not spec.positions.flags.writeable


def test_user_materials_are_untouched(tmp_path):
    write_model(tmp_path)
    mats = {"red": {"diffuse": [0.5, 0.5, 0.5]}}
    scene = scene_with(tmp_path, {"file": "models/two.obj"}, {"mesh": "cube", "material": "red"}, materials=mats)
    assert scene.materials["red"].diffuse == (0.5, 0.5, 0.5)
    assert scene.objects[-1].material == "red"
    assert scene.materials["two.obj/red"].diffuse == (1.0, 0.0, 0.0)


def test_named_material_applies_to_every_face(tmp_path):
    path = write_model(tmp_path)
    scene = scene_with(tmp_path, {"file": "models/two.obj", "material": "grey"}, materials={"grey": {}})
    (obj,) = scene.objects
    assert obj.mesh.kind == "file" and obj.mesh.path == path and obj.material == "grey"
    assert set(scene.materials) == {"grey"} and scene.warnings == ()


def test_obj_without_materials_stays_one_file_object(tmp_path):
    path = write_model(tmp_path, obj="v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", mtl=None)
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    (obj,) = scene.objects
    assert obj.mesh.kind == "file" and obj.mesh.path == path and obj.material == "default"
    assert obj.name == "objects[0]" and scene.warnings == ()


def test_missing_mtllib_is_a_warning_and_faces_use_the_default(tmp_path):
    write_model(tmp_path, mtl=None)
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    (obj,) = scene.objects
    assert obj.material == "default" and obj.mesh.kind == "file"
    assert scene.materials == {}
    assert len(scene.warnings) == 2
    assert "mtllib 'two.mtl': file not found" in scene.warnings[0]
    assert str(tmp_path / "models" / "two.mtl") in scene.warnings[0]
    assert "usemtl 'red', 'blue'" in scene.warnings[1] and "default material" in scene.warnings[1]


def test_unknown_usemtl_is_a_warning_and_uses_the_default(tmp_path):
    write_model(tmp_path, mtl="newmtl red\nKd 1 0 0\n")
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    assert [o.material for o in scene.objects] == ["two.obj/red", "default", "two.obj/red"]
    assert scene.objects[1].name == "two.obj:left:blue"
    (w,) = scene.warnings
    assert w == f"{tmp_path / 'models' / 'two.obj'}: usemtl 'blue': not defined in 'two.mtl'; " \
        "those faces use the default material"


def test_mtl_warnings_reach_the_scene(tmp_path):
    write_model(tmp_path, mtl=TWO_MTL + "newmtl glass\nillum 6\nmap_Kd g.png\n")
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    mtl = tmp_path / "models" / "two.mtl"
    assert f"{mtl}: material 'glass': illum 6 asks for refraction, which needs ray tracing; rendered without it" \
        in scene.warnings
    # A diffuse map that cannot be read is one counted warning (read leniently), naming its line.
    assert f"{mtl}: 1 texture map could not be used (first at line 13: map_Kd 'g.png': file not found " \
        f"(looked for {str(mtl.parent / 'g.png')!r})); its material uses its Kd alone" in scene.warnings


def test_same_file_twice_shares_its_materials(tmp_path):
    write_model(tmp_path, mtl=TWO_MTL + "newmtl glass\nillum 6\n")
    scene = scene_with(tmp_path, {"file": "models/two.obj"}, {"file": "models/two.obj", "transform": {"translate": [5, 0, 0]}})
    assert len(scene.objects) == 6
    assert len(scene.materials) == 4
    assert len(scene.warnings) == 1  # not repeated


def test_name_collision_with_a_user_material_is_an_error(tmp_path):
    write_model(tmp_path)
    errors = scene_errors(tmp_path, {"file": "models/two.obj"}, materials={"two.obj/red": {}})
    (line,) = errors
    assert line.startswith('s.toml: materials."two.obj/red": ')
    assert "imported from" in line and "two.mtl" in line and "objects[0]" in line


def test_two_obj_files_with_one_name_and_different_materials_collide(tmp_path):
    write_model(tmp_path)
    other = tmp_path / "other"
    other.mkdir()
    (other / "two.obj").write_text(TWO_TONE)
    (other / "two.mtl").write_text(TWO_MTL.replace("Kd 1 0 0", "Kd 0.5 0 0"))
    errors = scene_errors(tmp_path, {"file": "models/two.obj"}, {"file": "other/two.obj"})
    (line,) = errors
    assert line.startswith("s.toml: objects[1].file: material 'two.obj/red' from ")
    assert "differs" in line


def test_bad_obj_lines_are_validation_errors(tmp_path):
    write_model(tmp_path, obj="v 0 0 0\nv 1 0\nf 1 2 3\nusemtl x\n")
    errors = scene_errors(tmp_path, {"file": "models/two.obj", "strict": True})
    obj = tmp_path / "models" / "two.obj"
    assert errors == [
        f"{obj}:2: vertex: expected 3 coordinates (optionally w or r g b), got 2",
        f"{obj}:3: vertex index 2 out of range (1 vertices defined)",
    ]
    # Also with a named material: `check` sees a broken mesh file.
    errors = scene_errors(tmp_path, {"file": "models/two.obj", "material": "default", "strict": True})
    assert len(errors) == 2


def test_bad_mtl_lines_are_validation_errors(tmp_path):
    write_model(tmp_path, mtl="newmtl red\nKd 1 0\nillum 12\n")
    errors = scene_errors(tmp_path, {"file": "models/two.obj", "strict": True}, {"mesh": "cube", "material": "nope"})
    mtl = tmp_path / "models" / "two.mtl"
    assert errors[:2] == [
        f"{mtl}:2: Kd: expected r g b (or one number for all three), got 2 numbers",
        f"{mtl}:3: illum: expected an integer in 0..10, got 12",
    ]
    assert errors[2].startswith("s.toml: objects[1].material: ")


def test_several_mtllibs_first_definition_wins(tmp_path):
    obj = "mtllib a.mtl b.mtl\nmtllib c.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\nusemtl n\nf 3 2 1\n"
    write_model(tmp_path, obj=obj, mtl="newmtl m\nKd 1 0 0\n", mtl_name="a.mtl")
    (tmp_path / "models" / "b.mtl").write_text("newmtl m\nKd 0 1 0\nnewmtl n\nKd 0 0 1\n")
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    assert scene.materials["two.obj/m"].diffuse == (1.0, 0.0, 0.0)
    assert scene.materials["two.obj/n"].diffuse == (0.0, 0.0, 1.0)
    assert any("material 'm' is also defined in" in w for w in scene.warnings)
    assert any("mtllib 'c.mtl': file not found" in w for w in scene.warnings)


def test_group_names_fall_back_to_o_then_default(tmp_path):
    obj = "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\no thing\nf 1 2 3\ng grp\nf 1 2 3\n"
    write_model(tmp_path, obj=obj)
    scene = scene_with(tmp_path, {"file": "models/two.obj"})
    assert [o.name for o in scene.objects] == ["two.obj:default:red", "two.obj:thing:red", "two.obj:grp:red"]


def render_small(scene, **kw):
    return rz.render(scene, width=96, height=72, **kw)


def test_expanded_object_renders_like_the_single_mesh(tmp_path):
    # A smooth, bent strip split across materials with identical parameters:
    # with whole-mesh normals the split is invisible.
    rows = []
    for i in range(7):
        x = i / 3 - 1
        rows += [f"v {x} {-0.6} {-0.5 * x * x}", f"v {x} {0.6} {-0.5 * x * x}"]
    faces = []
    for i in range(6):
        a, b = 2 * i + 1, 2 * i + 3
        faces.append((f"usemtl {'p' if i < 3 else 'q'}", f"f {a} {b} {b + 1} {a + 1}"))
    text = "mtllib s.mtl\n" + "\n".join(rows) + "\n" + "\n".join(f"{u}\n{f}" for u, f in faces) + "\n"
    params = "Ka 0.2 0.1 0.1\nKd 0.7 0.3 0.2\nKs 0.5 0.5 0.5\nNs 20\nillum 2\n"
    write_model(tmp_path, obj=text, mtl=f"newmtl p\n{params}newmtl q\n{params}", name="s.obj", mtl_name="s.mtl")
    base = {
        "camera": {"position": [0, 0.3, 3], "look_at": [0, 0, -0.2], "fov": 50},
        "lights": [{"type": "point", "position": [2, 2, 3]}],
        "materials": {"same": {"ambient": [0.2, 0.1, 0.1], "diffuse": [0.7, 0.3, 0.2],
                               "specular": [0.5, 0.5, 0.5], "shininess": 20}},
    }
    split = scene_from_dict({**base, "objects": [{"file": "models/s.obj"}]}, base_dir=tmp_path)
    whole = scene_from_dict({**base, "objects": [{"file": "models/s.obj", "material": "same"}]}, base_dir=tmp_path)
    assert len(split.objects) == 2 and len(whole.objects) == 1
    for shading in ("gouraud", "phong"):
        a, b = render_small(split, shading=shading), render_small(whole, shading=shading)
        np.testing.assert_array_equal(a.face, b.face)
        np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-9, atol=1e-12)
        assert (a.face >= 0).mean() > 0.1


def test_expanded_materials_render_in_their_colours(tmp_path):
    write_model(tmp_path)
    scene = scene_from_dict(
        {
            "camera": {"projection": "orthographic", "position": [1.5, 0.5, 5], "look_at": [1.5, 0.5, 0], "height": 1.2},
            "lights": [{"type": "directional", "direction": [0, 0, -1]}],
            "objects": [{"file": "models/two.obj"}],
        },
        base_dir=tmp_path,
    )
    result = rz.render(scene, width=90, height=30)
    row = result.rgb[15]
    left, middle, right = row[15], row[45], row[75]
    # Lit head-on: ambient 0.2 * 0.2 on every channel, plus the diffuse colour.
    np.testing.assert_allclose(left, [1.04, 0.04, 0.04])  # red
    assert middle[2] > middle[0] + 0.9 and middle[0] == middle[1]  # blue, with a white highlight
    np.testing.assert_allclose(right, [1.04, 0.04, 0.04])  # red again


# ---------------------------------------------------------------------------
# An OBJ on its own

OCTA = """\
mtllib octa.mtl
v {x1} {y} {z}
v {x0} {y} {z}
v {x} {y1} {z}
v {x} {y0} {z}
v {x} {y} {z1}
v {x} {y} {z0}
usemtl top
f 1 3 5
f 5 3 2
f 2 3 6
f 6 3 1
usemtl bottom
f 5 4 1
f 2 4 5
f 6 4 2
f 1 4 6
"""


def octa(tmp_path, centre=(10.0, -3.0, 5.0), r=2.0):
    x, y, z = centre
    text = OCTA.format(x=x, y=y, z=z, x0=x - r, x1=x + r, y0=y - r, y1=y + r, z0=z - r, z1=z + r)
    return write_model(tmp_path, obj=text, mtl="newmtl top\nKd 0.9 0.4 0.1\nnewmtl bottom\nKd 0.1 0.4 0.9\n",
                       name="octa.obj", mtl_name="octa.mtl")


def test_obj_scene_dict_defaults(tmp_path):
    path = octa(tmp_path)
    d = scene_dict_from_obj(path)
    assert d["objects"] == [{"file": "octa.obj", "name": "octa.obj"}]
    scene = load_scene(path)
    assert (scene.render.width, scene.render.height) == (640, 480)
    cam = scene.camera
    assert cam.projection == "perspective" and cam.fov == CAMERA_FOV
    np.testing.assert_allclose(cam.look_at, (10.0, -3.0, 5.0))
    offset = np.subtract(cam.position, cam.look_at)
    assert offset[2] > 0 and offset[1] > 0 and abs(offset[0]) < 1e-12  # from +z, slightly above
    dist = np.linalg.norm(offset)
    assert 0 < cam.near < dist - 2.0 and cam.far > dist + 2.0
    assert scene.ambient == (0.2, 0.2, 0.2)
    (light,) = scene.lights
    assert light.type == "point" and light.diffuse == (1.0, 1.0, 1.0) and light.specular == (1.0, 1.0, 1.0)
    lp = np.subtract(light.position, cam.position)
    assert lp[0] < 0 and lp[1] > 0  # above-left of the camera
    assert [o.name for o in scene.objects] == ["octa.obj:default:top", "octa.obj:default:bottom"]
    assert scene.source == str(path)


def test_obj_rendered_directly_is_centred(tmp_path):
    path = octa(tmp_path)
    result = rz.render(load_scene(path), width=160, height=120)
    covered = result.face >= 0
    assert covered.mean() > 0.05
    rows, cols = np.nonzero(covered)
    assert abs(cols.mean() - 80) < 160 * 0.03 and abs(rows.mean() - 60) < 120 * 0.05
    # The whole model is in view, not cut by the border.
    assert not (covered[0].any() or covered[-1].any() or covered[:, 0].any() or covered[:, -1].any())
    # Both materials show, lit.
    rgb = result.rgb[covered]
    assert (rgb[:, 0] > rgb[:, 2]).any() and (rgb[:, 2] > rgb[:, 0]).any()


def test_obj_without_faces_or_with_one_point_gets_a_camera(tmp_path):
    p = write_model(tmp_path, obj="v 1 1 1\n", mtl=None, name="p.obj")
    np.testing.assert_allclose(scene_dict_from_obj(p)["camera"]["look_at"], (1, 1, 1))
    # With nothing to draw, the scene is an error rather than a blank image.
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert info.value.errors == [f"{p}: has no faces to draw (no f statements, 1 vertex)"]


def test_missing_and_bad_obj(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_scene(tmp_path / "nope.obj")
    p = write_model(tmp_path, obj="v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", mtl=None, name="bad.obj")
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert info.value.errors == [f"{p}: has no faces to draw (2 lines skipped: 1 vertex with bad coordinates, "
                                 "1 face using a skipped vertex)"]
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "bad.obj", "strict": True}]}, base_dir=p.parent)
    assert info.value.errors[0].startswith(f"{p}:1: ")


def test_cli_renders_and_checks_an_obj(tmp_path, capsys):
    path = octa(tmp_path)
    (tmp_path / "models" / "octa.mtl").write_text("newmtl top\nillum 6\nnewmtl bottom\nKd 0 0 1\n")
    out = tmp_path / "o.png"
    assert main(["render", str(path), "-o", str(out), "--size", "64x48"]) == 0
    assert out.exists()
    err = capsys.readouterr().err
    assert "warning: " + str(tmp_path / "models" / "octa.mtl") + ": material 'top': illum 6 asks for refraction" in err
    assert main(["render", str(path), "-o", str(out), "--size", "64x48", "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["check", str(path)]) == 0
    captured = capsys.readouterr()
    assert "ok (2 objects, 1 lights, 2 materials)" in captured.out
    assert captured.err.startswith("warning: ")
    assert main(["check", str(tmp_path / "missing.obj")]) == 66


def test_bundled_obj_scene():
    scene = load_scene(ROOT / "scenes" / "obj.toml")
    names = [o.name for o in scene.objects]
    assert "shapes.obj:gem:glass" in names and "floor" in names
    assert scene.material_of(scene.objects[names.index("shapes.obj:gem:glass")]).name == "shapes.obj/glass"
    assert {"shapes.obj/red_plastic", "shapes.obj/green_matte", "shapes.obj/glass", "shapes.obj/sign", "floor"} \
        == set(scene.materials)
    assert any("material 'glass': illum 6 asks for refraction" in w for w in scene.warnings)
    assert scene.materials["shapes.obj/sign"].model == "unlit"
    assert scene.materials["shapes.obj/green_matte"].model == "lambert"


def test_parsing_an_obj_stays_within_its_stated_memory_bound(tmp_path):
    import tracemalloc

    from rasterizer.scene import obj_scene

    n = 60
    lines = [f"v {i * 0.37:.6f} {j * 0.91:.6f} {(i * j) % 7 * 0.11:.6f}" for i in range(n) for j in range(n)]
    lines += [f"f {i * n + j + 1} {i * n + j + 2} {(i + 1) * n + j + 2} {(i + 1) * n + j + 1}"
              for i in range(n - 1) for j in range(n - 1)]
    path = tmp_path / "grid.obj"
    path.write_text("\n".join(lines * 10) + "\n")  # ~1.8 MB: 36k vertices, 35k faces
    tracemalloc.start()
    try:
        obj_scene.read_obj_cached(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak <= path.stat().st_size * obj_scene.PARSE_BYTES_PER_FILE_BYTE
    assert peak >= path.stat().st_size * 4  # the bound is of the right order, not loose by far


def test_an_obj_whose_parse_would_not_fit_in_memory_is_refused_before_reading_it(tmp_path, monkeypatch):
    import rasterizer.system_memory as system_memory
    from rasterizer.scene import obj_scene

    path = tmp_path / "big.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" * 1000)
    monkeypatch.setattr(system_memory, "available_memory", lambda: (100_000, "available"))
    monkeypatch.setattr(obj_scene, "parse_obj", lambda *a, **k: pytest.fail("parsed anyway"))
    with pytest.raises(SceneError, match=r"big.obj: reading this OBJ needs about .* GiB while parsing, over 80% of"):
        obj_scene.read_obj_cached(path)
