"""The render plan: what it decides, and that pruning changes nothing but time."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.plan import plan

BASE = {
    "render": {"width": 40, "height": 30},
    "camera": {"position": [0, 1, 6], "look_at": [0, 0.4, 0], "fov": 45},
    "objects": [
        {"mesh": "sphere", "subdivisions": 2, "material": "shiny", "transform": {"translate": [-0.8, 0.5, 0]}},
        {"mesh": "cube", "material": "matte", "transform": {"translate": [0.9, 0.4, 0]}},
    ],
    "materials": {
        "shiny": {"model": "blinn-phong", "diffuse": [0.7, 0.2, 0.2], "specular": [1, 1, 1], "shininess": 40},
        "matte": {"model": "phong", "diffuse": [0.2, 0.6, 0.2], "specular": [0, 0, 0], "shininess": 10},
    },
    "lights": [
        {"type": "point", "position": [3, 4, 5]},
        {"type": "spot", "position": [0, 5, 0], "direction": [0, 1, 0], "cutoff": 20},  # points up, away
        {"type": "directional", "direction": [0, -1, 0], "color": [0, 0, 0]},
    ],
}


def scene(**changes):
    d = {**BASE, **changes}
    return rz.scene_from_dict(d)


def test_plan_drops_what_cannot_contribute_and_says_why():
    p = plan(scene())
    by_name = {m.name: m for m in p.materials}
    assert "specular" in by_name["shiny"].terms
    assert "specular" not in by_name["matte"].terms
    assert ("specular", "specular colour is black (ks = 0)") in by_name["matte"].skipped
    assert "emission" not in by_name["shiny"].terms
    kept = {lp.index: lp for lp in p.lights}
    assert kept[0].kept and kept[0].attenuation is False  # (1, 0, 0): no attenuation term
    assert not kept[1].kept and "cone misses" in kept[1].why
    assert not kept[2].kept and "black" in kept[2].why
    assert p.kept_lights == (0,)
    assert p.visibility in ("zbuffer", "scanline")  # opaque: never the A-buffer


def test_plan_prints_a_readable_explanation():
    text = str(plan(scene()))
    assert "visibility:" in text
    assert "light 1 (spot): dropped, its cone misses every object's bounding sphere" in text
    assert "skipped specular" in text


def test_translucent_material_calls_for_the_abuffer_and_only_then():
    assert plan(scene()).visibility != "abuffer"
    mats = {**BASE["materials"], "matte": {**BASE["materials"]["matte"], "opacity": 0.4}}
    p = plan(scene(materials=mats))
    assert p.visibility == "abuffer" and "matte" in p.visibility_reason


def test_auto_visibility_rule_follows_depth_complexity_and_triangle_size():
    layers = {"objects": [{"mesh": "plane", "size": 8, "transform": {"rotate": [90, 0, 0], "translate": [0, 0, -k]}}
                          for k in range(16)]}
    one = {"objects": [{"mesh": "plane", "size": 8, "transform": {"rotate": [90, 0, 0]}}]}
    small = {"objects": [{"mesh": "sphere", "subdivisions": 6}]}
    assert plan(scene(**layers)).visibility == "scanline"  # deep, large triangles
    assert plan(scene(**one)).visibility == "zbuffer"  # large but shallow
    assert plan(scene(**small)).visibility == "zbuffer"  # many small triangles


def test_stats_hold_the_plan_and_no_prune_keeps_everything():
    r = rz.render(scene())
    assert r.stats["plan"]["lights"][1]["kept"] is False
    full = plan(scene(), prune=False)
    assert all(lp.kept for lp in full.lights)
    assert all("specular" in m.terms for m in full.materials)


colour = st.tuples(*[st.sampled_from([0.0, 0.3, 1.0])] * 3)
material = st.fixed_dictionaries(
    {
        "model": st.sampled_from(["unlit", "lambert", "phong", "blinn-phong", "phong-normalized",
                                  "blinn-phong-normalized", "cook-torrance"]),
        "ambient": colour,
        "diffuse": colour,
        "specular": colour,
        "emission": colour,
        "shininess": st.sampled_from([0.0, 5.0, 60.0]),
    }
)
light = st.one_of(
    st.fixed_dictionaries({"type": st.just("point"), "position": st.just([2.0, 3.0, 4.0]), "color": colour,
                           "attenuation": st.sampled_from([[1.0, 0.0, 0.0], [1.0, 0.1, 0.01]])}),
    st.fixed_dictionaries({"type": st.just("directional"), "direction": st.just([-0.3, -1.0, -0.4]), "color": colour}),
    st.fixed_dictionaries({"type": st.just("spot"), "position": st.just([0.0, 4.0, 0.0]),
                           "direction": st.sampled_from([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]]),
                           "cutoff": st.sampled_from([15.0, 45.0]), "exponent": st.sampled_from([0.0, 4.0]),
                           "color": colour}),
)


@settings(max_examples=25)
@given(
    mats=st.lists(material, min_size=2, max_size=2),
    lights=st.lists(light, max_size=3),
    ambient=colour,
    shading=st.sampled_from(["flat", "gouraud", "phong"]),
)
def test_pruning_never_changes_the_image(mats, lights, ambient, shading):
    d = {
        **BASE,
        "materials": {"shiny": mats[0], "matte": mats[1]},
        "lights": lights,
        "ambient": {"color": list(ambient)},
        "render": {"width": 32, "height": 24, "shading": shading},
    }
    s = rz.scene_from_dict(d)
    pruned = rz.render(s)
    full = rz.render(s, prune=False)
    np.testing.assert_array_equal(pruned.face, full.face)
    np.testing.assert_array_equal(pruned.to_uint8(), full.to_uint8())
    np.testing.assert_allclose(pruned.rgb, full.rgb, rtol=1e-15, atol=0)


def test_an_effect_the_renderer_cannot_do_is_a_warning_naming_it():
    s = rz.scene_from_dict({**BASE, "lights": [{"type": "hemisphere", "position": [0, 3, 0]}, BASE["lights"][0]]})
    assert len(s.lights) == 1
    (warning,) = s.warnings
    assert "lights[0]" in warning and "hemisphere lights are not supported" in warning
    assert warning in str(plan(s))
    # A light type nobody knows stays an error, with a did-you-mean.
    with pytest.raises(rz.SceneError, match="spot"):
        rz.scene_from_dict({**BASE, "lights": [{"type": "spto", "position": [0, 3, 0]}]})


def test_samples_override_is_checked_against_the_scene_size():
    """A 40-pixel-wide scene may supersample 16x: the override is validated
    with the scene's own width, not the default 640."""
    r = rz.render(scene(render={"width": 40, "height": 30}), samples=16)
    assert r.rgb.shape == (30, 40, 3) and r.stats["samples_per_pixel"] == 256


@pytest.mark.parametrize("changes, expected", [
    ({}, ["z-buffer fill", "fused resolve and phong shading"]),
    ({"render": {**BASE["render"], "visibility": "scanline", "shading": "gouraud"}},
     ["scanline ET/AET walk", "fused resolve and gouraud shading"]),
    ({"materials": {**BASE["materials"], "shiny": {**BASE["materials"]["shiny"], "opacity": 0.5}}},
     ["A-buffer fill and compositing", "phong shading of fragments"]),
])
def test_the_plan_lists_the_kernels_its_pass_will_load(changes, expected):
    from rasterizer.pipeline import planned_kernels

    s = scene(**changes)
    kernels = planned_kernels(s, plan(s))
    assert kernels[0].startswith("front end") and list(kernels[1:]) == expected
    # The normal AOV needs the barycentrics: the opaque passes resolve into Fragments then.
    with_normal = planned_kernels(s, plan(s), aovs=("normal",))
    assert with_normal == kernels if "A-buffer" in expected[0] else with_normal[-1].endswith("shading of fragments")
    numpy_scene = rz.scene_from_dict({**BASE, **changes, "render": {**changes.get("render", BASE["render"]),
                                                                    "backend": "numpy"}})
    assert planned_kernels(numpy_scene, plan(numpy_scene)) == ()


def test_rasterizer_plan_prints_the_kernels(tmp_path, capsys):
    from rasterizer.cli import main

    toml = tmp_path / "scene.toml"
    toml.write_text("[render]\nwidth = 40\nheight = 30\n[camera]\nposition = [0, 1, 6]\n[[objects]]\nmesh = \"cube\"\n"
                    "[[lights]]\ntype = \"point\"\nposition = [3, 4, 5]\n")
    assert main(["plan", str(toml)]) == 0
    out = capsys.readouterr().out
    assert "kernels: front end (transform, setup, view space), z-buffer fill, fused resolve and phong shading" in out
    assert main(["plan", str(toml), "-D", "render.visibility=raycast"]) == 0
    assert "kernels: none (NumPy only)" in capsys.readouterr().out
