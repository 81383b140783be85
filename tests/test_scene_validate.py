"""scene_from_dict: defaults, conversions, and one precise line per problem."""

from __future__ import annotations

import copy
import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rasterizer.conventions import MAX_IMAGE_SIDE
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.scene.errors import ErrorCollector, format_path
from rasterizer.scene.schema import (
    DEFAULT_MATERIAL,
    LIGHT_TYPES,
    PRIMITIVES,
    Camera,
    Light,
    Material,
    MeshSpec,
    RenderSettings,
    Scene,
    Transform,
)
from rasterizer.scene.validate import (
    CAMERA_KEYS,
    LIGHT_KEYS,
    MATERIAL_KEYS,
    OBJECT_KEYS,
    PRIMITIVE_PARAMETERS,
    RENDER_KEYS,
    TOP_LEVEL_KEYS,
)

SRC = "scenes/x.toml"


def errors_of(d, **kw) -> list[str]:
    kw.setdefault("source", SRC)
    with pytest.raises(SceneError) as info:
        scene_from_dict(d, **kw)
    err = info.value
    assert str(err) == "\n".join(err.errors)
    for line in err.errors:
        assert line.startswith(kw["source"] + ": "), line
    return err.errors


def single_error(d, **kw) -> str:
    errs = errors_of(d, **kw)
    assert len(errs) == 1, errs
    return errs[0]


def tri_mesh():
    return {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]]}


DESIGN_SCENE = {
    "render": {
        "width": 640,
        "height": 480,
        "background": [0.05, 0.05, 0.08],
        "visibility": "auto",
        "shading": "phong",
        "samples": 1,
        "output": {"encoding": "srgb", "dither": False, "range": "clamp"},
    },
    "camera": {
        "projection": "perspective",
        "position": [0, 1.5, 6],
        "look_at": [0, 0.5, 0],
        "up": [0, 1, 0],
        "fov": 45,
        "near": 0.1,
        "far": 100,
    },
    "ambient": {"color": [0.1, 0.1, 0.1]},
    "lights": [
        {"type": "point", "position": [4, 6, 4], "color": [1, 1, 1], "attenuation": [1.0, 0.0, 0.02]},
        {"type": "spot", "position": [0, 5, 0], "direction": [0, -1, 0], "cutoff": 30, "exponent": 8},
    ],
    "materials": {
        "red_plastic": {
            "model": "blinn-phong",
            "ambient": [0.2, 0.02, 0.02],
            "diffuse": [0.8, 0.1, 0.1],
            "specular": [1, 1, 1],
            "shininess": 64,
            "emission": [0, 0, 0],
            "opacity": 1.0,
        }
    },
    "objects": [
        {
            "mesh": "sphere",
            "subdivisions": 4,
            "material": "red_plastic",
            "transform": {"translate": [0, 1, 0], "rotate": [0, 30, 0], "scale": 1.0},
        }
    ],
}


# --- valid scenes -------------------------------------------------------------


def test_empty_dict_is_an_empty_scene_with_defaults():
    scene = scene_from_dict({})
    assert scene == Scene()
    assert scene.render == RenderSettings()
    # near and far are not set, so both fit the scene's bounds at render time
    # (plan.fit_clip_planes); a Camera built in Python keeps its planes.
    assert scene.camera == Camera(fit=("near", "far"))
    assert scene.lights == () and scene.objects == ()
    assert isinstance(scene.materials, MappingProxyType) and len(scene.materials) == 0
    assert scene.source == "<dict>" and scene.base_dir is None


def test_source_and_base_dir_are_recorded(tmp_path):
    scene = scene_from_dict({}, source="a/b.toml", base_dir=str(tmp_path))
    assert scene.source == "a/b.toml"
    assert scene.base_dir == tmp_path and isinstance(scene.base_dir, Path)


def test_design_example_scene():
    scene = scene_from_dict(DESIGN_SCENE, source="design.toml")
    assert scene.render.width == 640 and type(scene.render.width) is int
    assert scene.render.background == (0.05, 0.05, 0.08)
    assert all(type(x) is float for x in scene.camera.position)
    assert scene.camera.position == (0.0, 1.5, 6.0)
    assert scene.camera.fov == 45.0
    assert scene.ambient == (0.1, 0.1, 0.1)
    point, spot = scene.lights
    assert point == Light(
        type="point",
        position=(4.0, 6.0, 4.0),
        ambient=(0.0, 0.0, 0.0),
        diffuse=(1.0, 1.0, 1.0),
        specular=(1.0, 1.0, 1.0),
        attenuation=(1.0, 0.0, 0.02),
    )
    assert spot.direction == (0.0, -1.0, 0.0) and spot.cutoff == 30 and spot.exponent == 8
    mat = scene.materials["red_plastic"]
    assert mat == Material(
        name="red_plastic",
        ambient=(0.2, 0.02, 0.02),
        diffuse=(0.8, 0.1, 0.1),
        specular=(1.0, 1.0, 1.0),
        shininess=64.0,
    )
    (obj,) = scene.objects
    assert obj.mesh == MeshSpec(kind="primitive", primitive="sphere", params={"subdivisions": 4, "radius": 1.0})
    assert obj.material == "red_plastic" and scene.material_of(obj) is mat
    assert obj.transform == Transform(translate=(0.0, 1.0, 0.0), rotate=(0.0, 30.0, 0.0), scale=(1.0, 1.0, 1.0))
    assert obj.name == "objects[0]" and obj.cull_backfaces is False


def test_input_dict_is_not_modified():
    d = copy.deepcopy(DESIGN_SCENE)
    scene_from_dict(d)
    assert d == DESIGN_SCENE


@pytest.mark.parametrize("primitive", PRIMITIVES)
def test_primitive_defaults_are_filled_in(primitive):
    scene = scene_from_dict({"objects": [{"mesh": primitive}]})
    spec = scene.objects[0].mesh
    assert spec.kind == "primitive" and spec.primitive == primitive
    assert dict(spec.params) == {k: p.default for k, p in PRIMITIVE_PARAMETERS[primitive].items()}
    assert isinstance(spec.params, MappingProxyType)


def test_primitive_parameters_given():
    scene = scene_from_dict({"objects": [{"mesh": "uv-sphere", "segments": 12, "rings": 6, "radius": 2}]})
    assert dict(scene.objects[0].mesh.params) == {"segments": 12, "rings": 6, "radius": 2.0}
    scene = scene_from_dict({"objects": [{"mesh": "plane", "size": 3.5, "divisions": 4}]})
    assert dict(scene.objects[0].mesh.params) == {"size": 3.5, "divisions": 4}
    scene = scene_from_dict({"objects": [{"mesh": "teapot", "level": 64}]})
    assert scene.objects[0].mesh.params["level"] == 64


def test_object_keys():
    scene = scene_from_dict(
        {"objects": [{"mesh": "cube", "cull": True, "name": "box", "transform": {"scale": [1, 2, 3]}}]}
    )
    obj = scene.objects[0]
    assert obj.cull_backfaces is True and obj.name == "box" and obj.material == "default"
    assert scene.material_of(obj) is DEFAULT_MATERIAL
    assert obj.transform.scale == (1.0, 2.0, 3.0)


def test_transform_matrix():
    m = [[1, 0, 0, 1], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    t = scene_from_dict({"objects": [{"mesh": "cube", "transform": {"matrix": m}}]}).objects[0].transform
    assert t.matrix == tuple(tuple(float(x) for x in row) for row in m)
    assert all(type(x) is float for row in t.matrix for x in row)
    t2 = scene_from_dict({"objects": [{"mesh": "cube", "transform": {"matrix": np.array(m)}}]}).objects[0].transform
    assert t2.matrix == t.matrix


def test_inline_mesh():
    d = {"objects": [{"mesh": {"positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "faces": [[0, 1, 2, 3]]}}]}
    spec = scene_from_dict(d).objects[0].mesh
    assert spec.kind == "inline"
    assert spec.positions.dtype == np.float64 and spec.positions.shape == (4, 3)
    assert not spec.positions.flags.writeable
    # Faces of one corner count become a read-only int64 array, as array input does.
    assert spec.faces.dtype == np.int64 and spec.faces.tolist() == [[0, 1, 2, 3]]
    assert not spec.faces.flags.writeable
    assert spec.normals is None


def test_file_mesh_resolves_against_base_dir(tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = scene_from_dict({"objects": [{"file": "models/tri.obj"}]}, base_dir=tmp_path)
    spec = scene.objects[0].mesh
    assert spec.kind == "file" and spec.path == tmp_path / "models" / "tri.obj" and spec.path.is_file()


def test_missing_mesh_file_names_the_path(tmp_path):
    line = single_error({"objects": [{"file": "models/bunny.obj"}]}, base_dir=tmp_path)
    assert line.startswith(f"{SRC}: objects[0].file: ")
    assert "'models/bunny.obj'" in line and "does not exist" in line
    assert str(tmp_path / "models" / "bunny.obj") in line


def test_directory_as_mesh_file(tmp_path):
    line = single_error({"objects": [{"file": "."}]}, base_dir=tmp_path)
    assert "objects[0].file" in line and "is a directory, not an OBJ file" in line


def test_orthographic_camera_allows_nonpositive_near():
    cam = scene_from_dict({"camera": {"projection": "orthographic", "height": 480, "near": -10, "far": 10}}).camera
    assert cam.projection == "orthographic" and cam.height == 480.0 and cam.near == -10.0


# --- lights --------------------------------------------------------------------


def test_light_direction_is_normalized():
    (light,) = scene_from_dict({"lights": [{"type": "directional", "direction": [0, -3, 4]}]}).lights
    assert light.direction == pytest.approx((0.0, -0.6, 0.8))
    assert math.isclose(math.hypot(*light.direction), 1.0)
    assert light.position is None


def test_tiny_and_huge_directions_normalize():
    for scale in (1e-200, 1e200):
        (light,) = scene_from_dict({"lights": [{"type": "directional", "direction": [scale, scale, 0]}]}).lights
        assert light.direction == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0))


def test_light_color_sets_diffuse_and_specular_not_ambient():
    (light,) = scene_from_dict({"lights": [{"type": "point", "position": [0, 0, 0], "color": [0.5, 0.25, 1]}]}).lights
    assert light.diffuse == (0.5, 0.25, 1.0) and light.specular == (0.5, 0.25, 1.0)
    assert light.ambient == (0.0, 0.0, 0.0)


def test_light_separate_colours_override_color_and_intensity_scales_all():
    d = {
        "lights": [
            {
                "type": "point",
                "position": [0, 0, 0],
                "color": [1, 1, 1],
                "specular": [0.5, 0.5, 0.5],
                "ambient": [0.1, 0.2, 0.3],
                "intensity": 2,
            }
        ]
    }
    (light,) = scene_from_dict(d).lights
    assert light.diffuse == (2.0, 2.0, 2.0)
    assert light.specular == (1.0, 1.0, 1.0)
    assert light.ambient == pytest.approx((0.2, 0.4, 0.6))


def test_spot_cutoff_180_is_allowed():
    (light,) = scene_from_dict(
        {"lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "cutoff": 180}]}
    ).lights
    assert light.cutoff == 180.0


@pytest.mark.parametrize(
    "light, path, needle",
    [
        ({"type": "point"}, "lights[0].position", "missing"),
        ({"type": "directional"}, "lights[0].direction", "missing"),
        ({"type": "spot", "position": [0, 0, 0]}, "lights[0].direction", "missing"),
        ({"position": [0, 0, 0]}, "lights[0].type", "missing; expected one of 'point', 'directional', 'spot'"),
        ({"type": "point", "position": [0, 0, 0], "direction": [0, 1, 0]}, "lights[0].direction", "no direction"),
        ({"type": "directional", "direction": [0, 1, 0], "position": [0, 0, 0]}, "lights[0].position", "no position"),
        ({"type": "point", "position": [0, 0, 0], "cutoff": 30}, "lights[0].cutoff", "only spot lights"),
        ({"type": "point", "position": [0, 0, 0], "intensity": -1}, "lights[0].intensity", "expected a number >= 0, got -1"),
        ({"type": "point", "position": [0, 0, 0], "attenuation": [0, 0, 0]}, "lights[0].attenuation", "not all zero"),
        ({"type": "point", "position": [0, 0, 0], "attenuation": [1, -1, 0]}, "lights[0].attenuation", "expected 3 numbers >= 0, got [1, -1, 0]"),
        ({"type": "spot", "position": [0, 0, 0], "direction": [0, -1, 0], "cutoff": 91}, "lights[0].cutoff", "expected a number in [0, 90] or 180, got 91"),
        ({"type": "spot", "position": [0, 0, 0], "direction": [0, -1, 0], "cutoff": -1}, "lights[0].cutoff", "[0, 90] or 180"),
        ({"type": "spot", "position": [0, 0, 0], "direction": [0, -1, 0], "exponent": 129}, "lights[0].exponent", "expected a number in [0, 128], got 129"),
        ({"type": "spot", "position": [0, 0, 0], "direction": [0, 0, 0]}, "lights[0].direction", "expected a nonzero vector"),
        ({"type": "directional", "direction": [0, -1, 0], "attenuation": [1, 0, 0]}, "lights[0].attenuation", "not attenuated"),
    ],
)
def test_light_errors(light, path, needle):
    line = single_error({"lights": [light]})
    assert line.startswith(f"{SRC}: {path}: "), line
    assert needle in line


def test_the_brief_example_line_exactly():
    d = {"lights": [{"type": "point", "position": [0, 0, 0]}, {"type": "point", "position": [0, 0, 0], "color": [1, 1]}]}
    assert single_error(d) == "scenes/x.toml: lights[1].color: expected 3 numbers >= 0, got 2"


# --- materials -------------------------------------------------------------------


def test_material_color_ka_kd_ks():
    m = scene_from_dict({"materials": {"m": {"color": [1, 0.5, 0], "ka": 0.1, "kd": 0.9, "ks": 0.5}}}).materials["m"]
    assert m.ambient == pytest.approx((0.1, 0.05, 0.0))
    assert m.diffuse == pytest.approx((0.9, 0.45, 0.0))
    assert m.specular == (0.5, 0.5, 0.5)


def test_material_white_color_alone_is_the_opengl_default():
    m = scene_from_dict({"materials": {"m": {"color": [1, 1, 1]}}}).materials["m"]
    assert dataclasses.replace(m, name="default") == DEFAULT_MATERIAL


def test_material_ks_scales_a_tinted_specular():
    gold = [1.0, 0.8, 0.3]
    m = scene_from_dict({"materials": {"gold": {"diffuse": [0.1, 0.1, 0.1], "specular": gold, "ks": 0.5}}}).materials["gold"]
    assert m.specular == pytest.approx((0.5, 0.4, 0.15))


def test_material_color_with_explicit_ambient_sets_only_diffuse():
    m = scene_from_dict({"materials": {"m": {"color": [1, 0, 0], "ambient": [0.3, 0.3, 0.3]}}}).materials["m"]
    assert m.ambient == (0.3, 0.3, 0.3) and m.diffuse == pytest.approx((0.8, 0.0, 0.0))


def test_materials_are_read_only_mapping():
    scene = scene_from_dict({"materials": {"a": {}, "b": {"model": "unlit"}}})
    assert isinstance(scene.materials, MappingProxyType)
    assert scene.materials["a"] == Material(name="a")
    assert scene.materials["b"].model == "unlit"
    with pytest.raises(TypeError):
        scene.materials["c"] = Material(name="c")  # type: ignore[index]


@pytest.mark.parametrize(
    "mat, path, needle",
    [
        ({"shininess": -1}, "materials.m.shininess", "expected a number >= 0, got -1"),
        ({"opacity": 1.5}, "materials.m.opacity", "expected a number in [0, 1], got 1.5"),
        ({"opacity": -0.1}, "materials.m.opacity", "expected a number in [0, 1], got -0.1"),
        ({"model": "blin-phong"}, "materials.m.model", "did you mean 'blinn-phong'?"),
        ({"color": [1, 1, 1], "ka": 0.2, "ambient": [0, 0, 0]}, "materials.m.ka", "got both"),
        ({"color": [1, 1, 1], "kd": 0.2, "diffuse": [0, 0, 0]}, "materials.m.kd", "got both"),
        ({"kd": 0.5}, "materials.m.kd", "expected a color"),
        ({"color": [1, 1, 1], "ks": 2}, "materials.m.ks", "expected a number in [0, 1], got 2"),
        ({"color": [1, 1, 1], "ambient": [0, 0, 0], "diffuse": [0, 0, 0]}, "materials.m.color", "explicit ambient and diffuse"),
        ({"diffuse": [1, -1, 1]}, "materials.m.diffuse", "expected 3 numbers >= 0"),
        ({"shinyness": 3}, "materials.m.shinyness", "unknown key; did you mean 'shininess'?"),
    ],
)
def test_material_errors(mat, path, needle):
    line = single_error({"materials": {"m": mat}})
    assert line.startswith(f"{SRC}: {path}: "), line
    assert needle in line


def test_material_names_with_spaces_are_quoted_in_paths():
    line = single_error({"materials": {"red plastic": {"opacity": 2}}})
    assert line.startswith(f'{SRC}: materials."red plastic".opacity: ')


def test_undefined_material_reference():
    d = {"materials": {"red_plastic": {}}, "objects": [{"mesh": "cube", "material": "red_plastc"}]}
    line = single_error(d)
    assert line.startswith(f"{SRC}: objects[0].material: expected a material")
    assert "got 'red_plastc'; did you mean 'red_plastic'?" in line


def test_broken_material_does_not_cascade_into_objects():
    d = {"materials": {"m": {"opacity": 2}}, "objects": [{"mesh": "cube", "material": "m"}]}
    assert single_error(d).startswith(f"{SRC}: materials.m.opacity: ")


# --- render, camera, top level ---------------------------------------------------


@pytest.mark.parametrize(
    "d, path, needle",
    [
        ({"render": {"width": 0}}, "render.width", f"expected an integer in [1, {MAX_IMAGE_SIDE}], got 0"),
        ({"render": {"height": -5}}, "render.height", "got -5"),
        ({"render": {"width": MAX_IMAGE_SIDE + 1}}, "render.width", f"got {MAX_IMAGE_SIDE + 1}"),
        ({"render": {"width": 640.0}}, "render.width", "expected an integer in [1, 8192], got 640.0"),
        ({"render": {"width": True}}, "render.width", "got a boolean (true)"),
        ({"render": {"width": "640"}}, "render.width", "got the string '640'"),
        ({"render": {"samples": 0}}, "render.samples", "expected an integer >= 1, got 0"),
        ({"render": {"samples": 64}}, "render.samples", "max(width, height) * samples"),
        ({"render": {"visibility": "zbufer"}}, "render.visibility", "got 'zbufer'; did you mean 'zbuffer'?"),
        ({"render": {"shading": "gourand"}}, "render.shading", "did you mean 'gouraud'?"),
        ({"render": {"backend": "cuda"}}, "render.backend", "expected one of 'numba', 'numpy', got 'cuda'"),
        ({"render": {"background": [0, 0, math.nan]}}, "render.background", "got [0, 0, nan]"),
        ({"render": {"background": "black"}}, "render.background", "got the string 'black'"),
        ({"render": {"output": {"encoding": "sRGB "}}}, "render.output.encoding", "expected one of 'srgb'"),
        ({"render": {"output": {"encoding": "gamma", "gamma": 0}}}, "render.output.gamma", "expected a number > 0, got 0"),
        ({"render": {"output": {"gamma": 2.0}}}, "render.output.gamma", "only used with encoding = 'gamma'"),
        ({"render": {"output": {"dither": 1}}}, "render.output.dither", "expected true or false, got 1"),
        ({"render": {"output": {"range": "clip"}}}, "render.output.range", "did you mean 'clamp'?"),
        ({"render": {"output": "srgb"}}, "render.output", "expected a table, got the string 'srgb'"),
        ({"render": [640, 480]}, "render", "expected a table, got [640, 480]"),
        ({"camera": {"fvo": 30}}, "camera.fvo", "unknown key; did you mean 'fov'?"),
        ({"camera": {"fov": 0}}, "camera.fov", "expected a number in (0, 180), got 0"),
        ({"camera": {"fov": 180}}, "camera.fov", "got 180"),
        ({"camera": {"fov": math.inf}}, "camera.fov", "got inf"),
        ({"camera": {"near": 0}}, "camera.near", "expected a number > 0 for a perspective camera, got 0"),
        ({"camera": {"near": -1, "projection": "perspective"}}, "camera.near", "got -1"),
        ({"camera": {"near": 10, "far": 5}}, "camera.far", "expected a number > near (10), got 5"),
        ({"camera": {"near": 200}}, "camera.near", "expected a number < far (100.0), got 200"),
        ({"camera": {"projection": "orthographic", "near": 1, "far": 1}}, "camera.far", "> near"),
        ({"camera": {"height": 0}}, "camera.height", "expected a number > 0, got 0"),
        ({"camera": {"position": [1, 2, 3], "look_at": [1, 2, 3]}}, "camera.look_at", "different from camera.position"),
        ({"camera": {"up": [0, 0, 0]}}, "camera.up", "nonzero"),
        ({"camera": {"up": [0, 0, -2]}}, "camera.up", "not parallel to the view direction"),
        ({"camera": {"projection": "perspecitve"}}, "camera.projection", "did you mean 'perspective'?"),
        ({"camera": {"position": [0, 0]}}, "camera.position", "expected 3 numbers, got 2"),
        ({"ambient": {"color": [-1, 0, 0]}}, "ambient.color", "expected 3 numbers >= 0, got [-1, 0, 0]"),
        ({"ambient": [0.1, 0.1, 0.1]}, "ambient", "expected a table"),
        ({"ambient": {"colour": [0.1, 0.1, 0.1]}}, "ambient.colour", "did you mean 'color'?"),
        ({"lights": {"type": "point"}}, "lights", "expected an array of tables ([[lights]]), got a table"),
        ({"lights": [5]}, "lights[0]", "expected a table, got 5"),
        ({"objects": "cube"}, "objects", "expected an array of tables ([[objects]])"),
        ({"materials": [1]}, "materials", "expected a table of named materials"),
        ({"materials": {"m": 3}}, "materials.m", "expected a table, got 3"),
        ({"camra": {}}, "camra", "unknown key; did you mean 'camera'?"),
        ({"zzz": {}}, "zzz", "unknown key; expected one of 'render', 'camera'"),
    ],
)
def test_section_errors(d, path, needle):
    line = single_error(d)
    assert line.startswith(f"{SRC}: {path}: "), line
    assert needle in line, line


def test_non_table_top_level():
    for junk in (None, [], "scene", 3, np.zeros(3)):
        line = single_error(junk)
        assert line.startswith(f"{SRC}: expected a table"), line


def test_booleans_are_not_numbers_anywhere():
    errs = errors_of(
        {
            "render": {"samples": True},
            "camera": {"fov": False, "position": [True, 0, 0]},
            "materials": {"m": {"shininess": True}},
            "objects": [{"mesh": "sphere", "subdivisions": True}],
        }
    )
    assert len(errs) == 5
    assert all("boolean" in e or "true" in e for e in errs), errs


def test_nan_and_inf_are_rejected():
    errs = errors_of(
        {
            "camera": {"near": math.nan, "far": math.inf},
            "materials": {"m": {"shininess": math.inf, "diffuse": [math.nan, 0, 0]}},
            "lights": [{"type": "point", "position": [0, -math.inf, 0]}],
        }
    )
    assert len(errs) == 5
    assert sum("nan" in e for e in errs) == 2 and sum("inf" in e for e in errs) == 3


def test_huge_python_ints_do_not_overflow():
    errs = errors_of({"camera": {"fov": 10**400}, "render": {"width": 10**400}})
    assert len(errs) == 2 and all("..." in e for e in errs)
    line = single_error({"camera": {"fov": -(10**5000)}})
    assert line.startswith(f"{SRC}: camera.fov: expected a number in (0, 180), got an integer of ")


def test_overflowing_products_are_errors_not_infinities():
    d = {"lights": [{"type": "point", "position": [0, 0, 0], "color": [1e300, 1, 1], "intensity": 1e300}]}
    assert single_error(d).startswith(f"{SRC}: lights[0].intensity: expected a number whose product")
    # Points that far out are outside the world range (conventions.MAX_COORDINATE)
    # before their difference could overflow.
    line = single_error({"camera": {"position": [0, 0, 0], "look_at": [-1e308, 0, 0]}})
    assert line.startswith(f"{SRC}: camera.look_at: expected 3 numbers within +-1e+15 (the supported world range)")


def test_did_you_mean_ignores_case():
    assert single_error({"camera": {"FOV": 30}}) == f"{SRC}: camera.FOV: unknown key; did you mean 'fov'?"
    assert "did you mean 'phong'?" in single_error({"render": {"shading": "Phong"}})


#: A key or value no person types: its message must stay short and it gets no "did you mean".
HUGE = 10_000_000


@pytest.mark.parametrize(
    "make, path_start",
    [
        (lambda s: {"camera": {"fov" + s: 30}}, "camera.'fovxxxx"),
        (lambda s: {s: {}}, "'xxxx"),
        (lambda s: {"materials": {"m" + s: {"diffuse": "red"}}}, "materials.'mxxx"),
        (lambda s: {"render": {"shading": "phong" + s}}, "render.shading: expected one of"),
        (lambda s: {"materials": {"m": {}}, "objects": [{"mesh": "cube", "material": "m" + s}]},
         "objects[0].material: expected a material"),
        (lambda s: {"animation": {"frames": [1, 2], "keyframes": {"camera.fov!" + s: {1: 1}}}},
         "animation.keyframes.'camera.fov!xxx"),
        (lambda s: {"animation": {"frames": [1, 2], "keyframes": {"camera.fov": {"1" + s: 1}}}},
         'animation.keyframes."camera.fov".\'1xxx'),
    ],
)
def test_huge_keys_and_names_give_a_short_message_without_a_suggestion(make, path_start):
    """Every key or string a message quotes is an excerpt; "did you mean" is
    looked for only for words of sane length (difflib on a 200 MB key took
    minutes and gigabytes)."""
    line = single_error(make("x" * HUGE))
    assert len(line) < 500, line[:600]
    assert line.startswith(f"{SRC}: {path_start}"), line
    assert "did you mean" not in line
    assert "characters)" in line


def test_a_huge_override_key_gives_a_short_message():
    from rasterizer.overrides import OverrideError, apply_override

    d = {}
    apply_override(d, "camera.fov" + "x" * HUGE, 30)
    line = single_error(d)
    assert len(line) < 500 and line.startswith(f"{SRC}: camera.'fovxxxx") and "did you mean" not in line
    with pytest.raises(OverrideError) as info:
        apply_override({}, "camera.fov" + "!" * HUGE, 30)
    assert len(str(info.value)) < 500 and "bad key path 'camera.fov!!!" in str(info.value)


def test_a_deep_override_key_path_costs_linear_time():
    from rasterizer.overrides import OverrideError, apply_override

    d = {}
    apply_override(d, ".".join(["a"] * 100_000), 1)  # each step once, not each prefix again
    with pytest.raises(OverrideError) as info:
        apply_override({"a": 1}, "a" + ".b" * 100_000, 1)
    assert str(info.value) == "a.b: 'a' is not a table"


@pytest.mark.parametrize(
    "d",
    [
        {10**5000: 1},  # repr() refuses an int of over 4300 digits
        {"camera": {10**5000: 1}},
        {"materials": {10**5000: {}}},
        {"animation": {"frames": [1, 2], "keyframes": {"camera.fov": {"9" * 5000: 1}}}},
        {"animation": {"frames": [1, 2], "keyframes": {"camera.fov": {"\u00b2": 1}}}},  # a digit int() refuses
        {"animation": {"frames": [1, 2], "keyframes": {"camera[" + "9" * 5000 + "]": {1: 1}}}},
    ],
)
def test_keys_without_a_repr_or_int_value_are_errors_not_tracebacks(d):
    line = single_error(d)
    assert len(line) < 500


def test_did_you_mean_is_looked_for_only_so_often():
    """Many misnamed references among many materials: the message lists a
    few names and the suggestions stop, so the cost stays linear."""
    from rasterizer.scene.checks import SUGGEST_MAX_LOOKUPS
    from rasterizer.scene.sections.materials import DEFINED_SHOWN

    materials = {f"mat{i}": {} for i in range(500)}
    objects = [{"mesh": "cube", "material": f"mat{i}x"} for i in range(SUGGEST_MAX_LOOKUPS + 5)]
    errs = errors_of({"materials": materials, "objects": objects})
    assert len(errs) == len(objects)
    assert "did you mean 'mat0'?" in errs[0] and "did you mean" not in errs[-1]
    assert f"and {500 - DEFINED_SHOWN} more" in errs[0] and all(len(e) < 500 for e in errs)


def test_samples_times_image_side_stays_within_the_guard_band():
    assert scene_from_dict({"render": {"width": 640, "samples": 12}}).render.samples == 12
    line = single_error({"render": {"width": 640, "samples": 13}})
    assert line == (
        f"{SRC}: render.samples: expected an integer >= 1 with max(width, height) * samples <= "
        f"{MAX_IMAGE_SIDE}, got 13 (640 * 13 = 8320)"
    )


def test_several_errors_are_collected_in_one_scene_error():
    d = {
        "render": {"width": 0, "visibility": "zbufer"},
        "camera": {"fvo": 30},
        "lights": [{"type": "point", "position": [0, 0, 0], "color": [1, 1]}],
        "materials": {"m": {"opacity": 2}},
        "objects": [{"mesh": "spher"}, {"file": "nope.obj"}],
        "extra": 1,
    }
    errs = errors_of(d)
    expected_prefixes = [
        f"{SRC}: extra: unknown key",
        f"{SRC}: render.width: ",
        f"{SRC}: render.visibility: ",
        f"{SRC}: camera.fvo: unknown key; did you mean 'fov'?",
        f"{SRC}: lights[0].color: expected 3 numbers >= 0, got 2",
        f"{SRC}: materials.m.opacity: ",
        f"{SRC}: objects[0].mesh: ",
        f"{SRC}: objects[1].file: ",
    ]
    assert len(errs) == len(expected_prefixes), errs
    for line, prefix in zip(errs, expected_prefixes):
        assert line.startswith(prefix), (line, prefix)
    assert "did you mean 'sphere'?" in errs[6]


# --- objects -------------------------------------------------------------------


@pytest.mark.parametrize(
    "obj, path, needle",
    [
        ({"mesh": "spher"}, "objects[0].mesh", "got 'spher'; did you mean 'sphere'?"),
        ({"mesh": "bunny.obj"}, "objects[0].mesh", "file = 'bunny.obj'"),
        ({"mesh": 3}, "objects[0].mesh", "expected a primitive name"),
        ({"mesh": "sphere", "subdivision": 2}, "objects[0].subdivision", "unknown key; did you mean 'subdivisions'?"),
        ({"mesh": "plane", "subdivisions": 2}, "objects[0].subdivisions", "unknown key; did you mean 'divisions'?"),
        ({"mesh": "cube", "radius": 2}, "objects[0].radius", "unknown key; not a parameter of 'cube' (its parameters: size)"),
        ({"mesh": "cube", "mateiral": "m"}, "objects[0].mateiral", "unknown key; did you mean 'material'?"),
        ({"mesh": "cube", "zzz": 2}, "objects[0].zzz", "unknown key; expected one of 'mesh', 'file'"),
        ({"mesh": "sphere", "subdivisions": 9}, "objects[0].subdivisions", "expected an integer in [0, 8], got 9"),
        ({"mesh": "sphere", "subdivisions": 2.0}, "objects[0].subdivisions", "got 2.0"),
        ({"mesh": "sphere", "radius": -1}, "objects[0].radius", "expected a number > 0, got -1"),
        ({"mesh": "uv-sphere", "segments": 2}, "objects[0].segments", "expected an integer in [3, 2048], got 2"),
        ({"mesh": "uv-sphere", "rings": 1}, "objects[0].rings", "expected an integer in [2, 1024], got 1"),
        ({"mesh": "plane", "divisions": 0}, "objects[0].divisions", "expected an integer in [1, 2048], got 0"),
        ({"mesh": "cube", "size": 0}, "objects[0].size", "expected a number > 0, got 0"),
        ({"mesh": "teapot", "level": 65}, "objects[0].level", "expected an integer in [1, 64], got 65"),
        ({"mesh": tri_mesh(), "radius": 1}, "objects[0].radius", "unknown key; primitive parameters need mesh"),
        ({"mesh": "cube", "file": "x.obj"}, "objects[0]", "expected either mesh or file, got both"),
        ({"material": "default"}, "objects[0]", "got neither"),
        ({"mesh": "cube", "cull": "yes"}, "objects[0].cull", "expected true or false, got the string 'yes'"),
        ({"mesh": "cube", "name": None}, "objects[0].name", "expected a string, got None"),
        ({"mesh": "cube", "material": 1}, "objects[0].material", "expected a material name, got 1"),
        ({"mesh": "cube", "file": None}, "objects[0]", "got both"),
        ({"file": 42}, "objects[0].file", "expected a path to a mesh file (a string), got 42"),
        ({"mesh": "cube", "transform": {"scale": 0}}, "objects[0].transform.scale", "nonzero"),
        ({"mesh": "cube", "transform": {"scale": [1, 0, 1]}}, "objects[0].transform.scale", "got [1, 0, 1]"),
        ({"mesh": "cube", "transform": {"translate": [1, 2]}}, "objects[0].transform.translate", "expected 3 numbers, got 2"),
        ({"mesh": "cube", "transform": {"rotation": [0, 0, 0]}}, "objects[0].transform.rotation", "did you mean 'rotate'?"),
        ({"mesh": "cube", "transform": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}, "objects[0].transform.matrix", "4x4"),
        ({"mesh": "cube", "transform": {"matrix": np.zeros((4, 4))}}, "objects[0].transform.matrix", "singular"),
        ({"mesh": "cube", "transform": {"matrix": np.full((4, 4), np.nan)}}, "objects[0].transform.matrix", "nan"),
        ({"mesh": "cube", "transform": [1, 2, 3]}, "objects[0].transform", "expected a table"),
    ],
)
def test_object_errors(obj, path, needle):
    line = single_error({"objects": [obj]})
    assert line.startswith(f"{SRC}: {path}: "), line
    assert needle in line, line


@pytest.mark.parametrize(
    "mesh, path, needle",
    [
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 3]]}, "mesh.faces[0]", "expected vertex indices in [0, 2] (3 vertices), got [0, 1, 3]"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, -1, 2]]}, "mesh.faces[0]", "got [0, -1, 2]"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1]]}, "mesh.faces[0]", "expected 3 or more vertex indices, got 2"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2.0]]}, "mesh.faces[0]", "integer vertex indices"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2], 5]}, "mesh.faces[1]", "got 5"),
        ({"positions": [[0, 0, 0], [1, 0], [0, 1, 0]], "faces": [[0, 1, 2]]}, "mesh.positions[1]", "expected 3 finite numbers, got [1, 0]"),
        ({"positions": [[0, 0, 0], [1, 0, "0"], [0, 1, 0]], "faces": [[0, 1, 2]]}, "mesh.positions[1]", "expected 3 finite numbers"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, math.nan, 0]], "faces": [[0, 1, 2]]}, "mesh.positions[2]", "3 finite numbers"),
        ({"positions": np.zeros((3, 2)), "faces": [[0, 1, 2]]}, "mesh.positions", "(N, 3) array, got an array of shape (3, 2)"),
        ({"positions": "abc", "faces": [[0, 1, 2]]}, "mesh.positions", "got the string 'abc'"),
        ({"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}, "mesh.faces", "missing"),
        ({"faces": [[0, 1, 2]]}, "mesh.positions", "missing"),
        ({**tri_mesh(), "normals": [[0, 0, 1]]}, "mesh.normals", "expected 3 normals (one per vertex, like positions), got 1"),
        ({**tri_mesh(), "normals": [[0, 0, 1], [0, 0, 0], [0, 0, 1]]}, "mesh.normals[1]", "not all zero"),
        ({**tri_mesh(), "normal": [[0, 0, 1]] * 3}, "mesh.normal", "did you mean 'normals'?"),
        ({**tri_mesh(), "faces": np.array([[0, 1, 2]], dtype=float)}, "mesh.faces", "dtype float64"),
        ({**tri_mesh(), "faces": np.array([[0, 1, 5]])}, "mesh.faces[0]", "got [0, 1, 5]"),
        ({**tri_mesh(), "faces": np.array([[0, 1]])}, "mesh.faces", "3 or more"),
        ({**tri_mesh(), "faces": {"0": [0, 1, 2]}}, "mesh.faces", "expected a list of faces"),
    ],
)
def test_inline_mesh_errors(mesh, path, needle):
    line = single_error({"objects": [{"mesh": mesh}]})
    assert line.startswith(f"{SRC}: objects[0].{path}: "), line
    assert needle in line, line


def test_a_face_over_the_corner_limit_is_an_error_naming_it():
    from rasterizer.geometry.triangulate import MAX_FACE_CORNERS

    k = MAX_FACE_CORNERS + 1
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    positions = np.stack([np.cos(t), np.sin(t), np.zeros(k)], axis=1)
    big = list(range(k))
    line = single_error({"objects": [{"mesh": {"positions": positions, "faces": [[0, 1, 2], big]}}]})
    assert line == (f"{SRC}: objects[0].mesh.faces[1]: expected at most {MAX_FACE_CORNERS} vertex indices "
                    f"(the limit for a face, MAX_FACE_CORNERS), got {k}")
    line = single_error({"objects": [{"mesh": {"positions": positions, "faces": np.array([big])}}]})
    assert line.startswith(f"{SRC}: objects[0].mesh.faces: expected at most {MAX_FACE_CORNERS} vertex indices")


def test_many_bad_rows_are_summarised():
    positions = [[0, 0, 0]] * 3 + [[math.nan, 0, 0]] * 100
    errs = errors_of({"objects": [{"mesh": {"positions": positions, "faces": [[0, 1, 2]]}}]})
    assert len(errs) == 6
    assert errs[-1] == f"{SRC}: objects[0].mesh.positions: ... and 95 more bad vertex rows"
    faces = np.array([[0, 1, 7]] * 50)
    errs = errors_of({"objects": [{"mesh": {**tri_mesh(), "faces": faces}}]})
    assert len(errs) == 6 and "45 more bad faces" in errs[-1]


def test_bad_positions_skip_the_face_range_check_instead_of_cascading():
    line = single_error({"objects": [{"mesh": {"positions": None, "faces": [[0, 1, 2]]}}]})
    assert "objects[0].mesh.positions" in line


# --- NumPy input -----------------------------------------------------------------


def test_numpy_arrays_are_accepted_everywhere():
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
    normals = np.tile(np.array([0.0, 0.0, 1.0]), (4, 1))
    d = {
        "render": {"width": np.int64(64), "background": np.array([0.1, 0.2, 0.3])},
        "camera": {"position": np.array([0, 0, 5]), "fov": np.float32(30.0)},
        "ambient": {"color": np.array([0.1, 0.1, 0.1], dtype=np.float32)},
        "lights": [{"type": "directional", "direction": np.array([0.0, 0.0, -2.0])}],
        "materials": {"m": {"diffuse": np.array([1.0, 0.0, 0.0]), "shininess": np.float64(8)}},
        "objects": [
            {"mesh": {"positions": positions, "faces": faces, "normals": normals}, "material": "m"},
            {"mesh": "sphere", "subdivisions": np.int8(2), "transform": {"scale": np.float64(2.0)}},
        ],
    }
    scene = scene_from_dict(d)
    assert scene.render.width == 64 and type(scene.render.width) is int
    assert scene.render.background == (0.1, 0.2, 0.3)
    assert all(type(x) is float for x in scene.camera.position)
    assert scene.lights[0].direction == (0.0, 0.0, -1.0)
    assert scene.materials["m"].diffuse == (1.0, 0.0, 0.0)
    spec = scene.objects[0].mesh
    assert spec.positions.dtype == np.float64 and np.array_equal(spec.positions, positions)
    assert spec.faces.dtype == np.int64 and spec.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert not spec.faces.flags.writeable
    assert spec.normals.dtype == np.float64 and not spec.normals.flags.writeable
    assert scene.objects[1].mesh.params["subdivisions"] == 2
    assert type(scene.objects[1].mesh.params["subdivisions"]) is int
    assert scene.objects[1].transform.scale == (2.0, 2.0, 2.0)


def test_inline_arrays_are_copied_and_read_only():
    positions = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 2]], dtype=np.int64)
    spec = scene_from_dict({"objects": [{"mesh": {"positions": positions, "faces": faces}}]}).objects[0].mesh
    positions[0, 0] = 99.0
    faces[0, 0] = 1
    assert spec.positions[0, 0] == 0.0 and spec.faces[0, 0] == 0
    with pytest.raises(ValueError):
        spec.positions[0, 0] = 1.0
    with pytest.raises(ValueError):
        spec.faces[0, 0] = 1


def test_faces_as_list_of_arrays_and_ragged_object_array():
    rows = [np.array([0, 1, 2]), np.array([0, 3, 2, 1])]
    ragged = np.empty(2, dtype=object)
    ragged[:] = rows
    pos = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    for faces in (rows, ragged):
        spec = scene_from_dict({"objects": [{"mesh": {"positions": pos, "faces": faces}}]}).objects[0].mesh
        # Faces of different corner counts stay a tuple of index tuples.
        assert spec.faces == ((0, 1, 2), (0, 3, 2, 1))
        assert all(type(i) is int for f in spec.faces for i in f)


def test_boolean_arrays_are_not_numbers():
    line = single_error({"render": {"background": np.array([True, False, True])}})
    assert line.startswith(f"{SRC}: render.background: expected 3 numbers >= 0")


# --- frozen results --------------------------------------------------------------


def test_results_are_frozen():
    scene = scene_from_dict(DESIGN_SCENE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.render = RenderSettings()  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.render.width = 1  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.camera.fov = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.lights[0].type = "spot"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.objects[0].mesh.kind = "file"  # type: ignore[misc]
    with pytest.raises(TypeError):
        scene.objects[0].mesh.params["radius"] = 3  # type: ignore[index]
    assert isinstance(scene.lights, tuple) and isinstance(scene.objects, tuple)


# --- the error machinery ---------------------------------------------------------


def test_scene_error_lines():
    err = SceneError(["a: x: one", "a: y: two"])
    assert err.errors == ["a: x: one", "a: y: two"]
    assert str(err) == "a: x: one\na: y: two"
    assert SceneError("single").errors == ["single"]


def test_format_path_and_collector():
    assert format_path(("lights", 1, "color")) == "lights[1].color"
    assert format_path(("objects", 0, "mesh", "faces", 3)) == "objects[0].mesh.faces[3]"
    assert format_path(("materials", "a b", "ka")) == 'materials."a b".ka'
    c = ErrorCollector("f.toml")
    assert not c
    c.add(("camera", "fov"), "bad")
    c.add((), "whole file")
    with pytest.raises(SceneError) as info:
        c.raise_if_any()
    assert info.value.errors == ["f.toml: camera.fov: bad", "f.toml: whole file"]


def test_non_string_keys_do_not_crash():
    errs = errors_of({1: 2, None: 3, "camera": {(1, 2): 3}})
    assert len(errs) == 3 and all("unknown key" in e for e in errs)


def test_scene_package_does_not_import_numba():
    code = (
        "import sys, rasterizer.scene, rasterizer.scene.obj, rasterizer.scene.loader;"
        "rasterizer.scene.scene_from_dict({});"
        "assert 'numba' not in sys.modules, 'numba imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# --- fuzzing ---------------------------------------------------------------------

ALL_KEYS = sorted(
    set(TOP_LEVEL_KEYS)
    | set(RENDER_KEYS)
    | set(CAMERA_KEYS)
    | set(LIGHT_KEYS)
    | set(MATERIAL_KEYS)
    | set(OBJECT_KEYS)
    | {p for params in PRIMITIVE_PARAMETERS.values() for p in params}
    | {"positions", "faces", "normals", "translate", "rotate", "scale", "matrix", "encoding", "gamma", "dither", "range"}
)

leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.integers(min_value=-3, max_value=10),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from(PRIMITIVES + LIGHT_TYPES + ("default", "zbuffer", "orthographic", "gamma")),
    hnp.arrays(
        dtype=st.sampled_from([np.float64, np.int32, np.bool_, np.float32]),
        shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
    ),
)
junk = st.recursive(
    leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.tuples(children, children, children),
        st.dictionaries(st.one_of(st.sampled_from(ALL_KEYS), st.text(max_size=6)), children, max_size=5),
    ),
    max_leaves=25,
)


# Section values stay small: depth comes from the sections themselves, and
# generating big junk for every key makes the test slow without finding more.
small_junk = st.recursive(
    leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.one_of(st.sampled_from(ALL_KEYS), st.text(max_size=4)), children, max_size=3),
    ),
    max_leaves=6,
)


def section(keys, values=small_junk):
    return st.dictionaries(st.sampled_from(list(keys)), values, max_size=len(keys))


def mesh_values():
    small = st.integers(min_value=-1, max_value=4)
    return st.one_of(
        st.sampled_from(PRIMITIVES),
        st.fixed_dictionaries(
            {},
            optional={
                "positions": st.one_of(small_junk, st.lists(st.lists(st.floats(), min_size=2, max_size=4), max_size=5)),
                "faces": st.one_of(small_junk, st.lists(st.lists(small, max_size=5), max_size=4)),
                "normals": st.one_of(small_junk, st.lists(st.lists(st.floats(), min_size=3, max_size=3), max_size=4)),
            },
        ),
        small_junk,
    )


scene_like = st.fixed_dictionaries(
    {},
    optional={
        "render": st.one_of(section(RENDER_KEYS), small_junk),
        "camera": st.one_of(section(CAMERA_KEYS), small_junk),
        "ambient": st.one_of(section(("color",)), small_junk),
        "lights": st.one_of(st.lists(section(LIGHT_KEYS, st.one_of(small_junk, st.sampled_from(LIGHT_TYPES))), max_size=3), small_junk),
        "materials": st.one_of(st.dictionaries(st.text(max_size=4), section(MATERIAL_KEYS), max_size=3), small_junk),
        "objects": st.one_of(
            st.lists(
                st.builds(
                    lambda mesh, rest: {**rest, "mesh": mesh} if mesh is not None else rest,
                    st.one_of(st.none(), mesh_values()),
                    st.dictionaries(st.sampled_from(ALL_KEYS), small_junk, max_size=4),
                ),
                max_size=3,
            ),
            small_junk,
        ),
    },
)


# Validation is cheap, so the fuzz tests run several times the profile's
# example count (tests/conftest.py: dev, ci, thorough) rather than a fixed one.
FUZZ_EXAMPLES = 6 * settings.default.max_examples


def check_never_crashes(d):
    try:
        scene = scene_from_dict(d, source="fuzz.toml")
    except SceneError as e:
        assert e.errors, "a SceneError must say something"
        for line in e.errors:
            assert line.startswith("fuzz.toml: ") and len(line) > len("fuzz.toml: ")
        return
    assert isinstance(scene, Scene)


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(junk)
def test_fuzz_arbitrary_values(d):
    check_never_crashes(d)


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene_like)
def test_fuzz_scene_shaped_junk(d):
    check_never_crashes(d)


def _leaf_paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaf_paths(v, prefix + (k,))
    elif isinstance(node, list) and node and isinstance(node[0], (dict, list)):
        for i, v in enumerate(node):
            yield from _leaf_paths(v, prefix + (i,))
    yield prefix


LEAF_PATHS = [p for p in _leaf_paths(DESIGN_SCENE) if p]


@settings(max_examples=FUZZ_EXAMPLES, deadline=None)
@given(st.sampled_from(LEAF_PATHS), junk)
def test_fuzz_one_value_of_a_valid_scene(path, value):
    d = copy.deepcopy(DESIGN_SCENE)
    node = d
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    check_never_crashes(d)


def test_a_light_type_that_is_an_array_is_a_scene_error_not_a_crash():
    """Found by test_fuzz_scene_shaped_junk: `kind == "area"` on a NumPy array
    is an array, whose truth value raised ValueError out of validation."""
    import numpy as np

    for kind in (np.array([], dtype=float), np.array(["area"]), ["area"]):
        with pytest.raises(SceneError) as e:
            scene_from_dict({"lights": [{"type": kind}]}, source="fuzz.toml")
        assert any("lights[0].type" in line for line in e.value.errors), e.value.errors
