"""Lighting-term AOVs (issue 17, item 2): emission, ambient, diffuse, specular,
fog and background images whose sum is the linear image, per light on request.

Checked three ways: their sum against the rendered colour (the Numba
kernels' batched lighting, another formulation than the terms' NumPy
evaluation) on every shading mode, reflection model, light kind, fog mode,
visibility path and with supersampling; each term against a render of the
same scene with the other terms switched off in the scene itself (materials,
lights, ambient and background set to black); and the per-light terms
against renders with that light alone.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.shading.aov import TERM_NAMES, aov_names, split_term

MODELS = ("unlit", "lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance")
SHADINGS = ("flat", "gouraud", "phong")
ALL_TERMS = TERM_NAMES  # emission, ambient, diffuse, specular, fog, background
# The sum is another order of the same float64 operations: a few ulps of values near 1.
SUM_TOLERANCE = 1e-12


def scene_dict(model="blinn-phong", shading="phong", fog=None, width=48, height=36, **render):
    """Two spheres and a floor under a point light (attenuated), a spot light
    with a smooth cone, a directional light, light ambient colours and the
    global ambient; emissive, with a grey background."""
    material = {"model": model, "ambient": [0.3, 0.25, 0.2], "diffuse": [0.7, 0.5, 0.3],
                "emission": [0.05, 0.02, 0.01]}
    if model not in ("unlit", "lambert"):
        material.update(specular=[0.4, 0.4, 0.5], shininess=30)
    d = {
        "render": {"width": width, "height": height, "shading": shading, "background": [0.1, 0.12, 0.15], **render},
        "camera": {"position": [0, 1.2, 4.5], "look_at": [0, 0.3, 0], "fov": 45},
        "ambient": {"color": [0.1, 0.1, 0.1]},
        "lights": [
            {"type": "point", "position": [-2, 2.5, 2], "diffuse": [0.9, 0.6, 0.5], "specular": [1, 1, 1],
             "ambient": [0.05, 0.04, 0.03], "attenuation": [1, 0.05, 0.02]},
            {"type": "spot", "position": [1.5, 3, 1.5], "direction": [-0.4, -1, -0.4], "cutoff": 35,
             "inner_cutoff": 20, "exponent": 4, "color": [0.4, 0.6, 0.9], "ambient": [0.02, 0.03, 0.05]},
            {"type": "directional", "direction": [0.3, -1, -0.6], "color": [0.3, 0.35, 0.3]},
        ],
        "materials": {"m": material},
        "objects": [
            {"mesh": "uv-sphere", "segments": 16, "rings": 8, "material": "m",
             "transform": {"translate": [-0.7, 0.5, 0]}},
            {"mesh": "sphere", "subdivisions": 2, "material": "m", "transform": {"translate": [0.8, 0.4, -0.3],
                                                                                  "scale": 0.6}},
            {"mesh": "plane", "size": 5, "divisions": 4, "material": "m"},
        ],
    }
    if fog is not None:
        d["fog"] = fog
    return d


def render(d, aovs=ALL_TERMS, **overrides):
    return rz.render(rz.scene_from_dict(d), aovs=aovs, **overrides)


def term_sum(result, names=ALL_TERMS):
    return sum(result.aov[n] for n in names)


def assert_sums_to_colour(result, tolerance=SUM_TOLERANCE):
    err = np.abs(term_sum(result) - result.rgb).max()
    assert err <= tolerance, err


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("model", MODELS)
def test_terms_sum_to_the_linear_image(model, shading):
    r = render(scene_dict(model, shading))
    assert_sums_to_colour(r)
    covered = r.face >= 0
    assert covered.mean() > 0.5
    # Not a sum of black images: every term that the scene has shows.
    assert r.aov["emission"][covered].min() > 0 and r.aov["diffuse"].max() > 0.2
    assert np.all(r.aov["background"][covered] == 0) and np.all(r.aov["background"][~covered] == [0.1, 0.12, 0.15])
    assert not r.aov["fog"].any()
    if model == "unlit":
        # An unlit material is its colour (counted as diffuse) and emission.
        assert not r.aov["ambient"].any() and not r.aov["specular"].any()
        assert np.allclose(r.aov["diffuse"][covered], [0.7, 0.5, 0.3], rtol=0, atol=1e-15)
    else:
        # At least ka Ia_global everywhere, more where a light's ambient reaches.
        global_ambient = np.array([0.3, 0.25, 0.2]) * 0.1
        assert np.all(r.aov["ambient"][covered] >= global_ambient - 1e-15)
        assert (r.aov["ambient"][covered] > global_ambient + 0.01).any()
        assert (r.aov["specular"].max() > 0.05) == (model != "lambert")
        assert (r.aov["specular"].max() == 0) == (model == "lambert")
    for name in ALL_TERMS:
        assert r.aov[name].shape == r.rgb.shape and r.aov[name].dtype == np.float64


def _switched_off(d, keep):
    """The scene with every term but `keep` made black in the scene itself."""
    d = copy.deepcopy(d)
    m = d["materials"]["m"]
    d["render"]["background"] = [0, 0, 0]
    if "fog" in d:
        d["fog"]["color"] = [0, 0, 0]  # the blend then only scales by f
    if keep != "emission":
        m["emission"] = [0, 0, 0]
    if keep != "ambient":
        m["ambient"] = [0, 0, 0]
        d["ambient"]["color"] = [0, 0, 0]
    if keep != "diffuse":
        m["diffuse"] = [0, 0, 0]
    if keep != "specular":
        # Black specular light (Cook-Torrance's Schlick weight is not 0 where its F0 is).
        for light in d["lights"]:
            light["specular"] = [0, 0, 0]
    if keep == "emission":
        d["lights"] = []
    return d


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("model", ("lambert", "phong", "blinn-phong-normalized", "cook-torrance"))
@pytest.mark.parametrize("fog", (None, {"mode": "exp", "density": 0.15, "color": [0.5, 0.55, 0.6]}))
def test_each_term_is_the_scene_with_the_others_switched_off(model, shading, fog):
    # The obviously right evaluation: the renderer's own kernels on the scene
    # with the other terms made black (with fog, a black fog colour: f times the term).
    d = scene_dict(model, shading, fog)
    r = render(d)
    for term in ("emission", "ambient", "diffuse", "specular"):
        alone = render(_switched_off(d, term), aovs=()).rgb
        assert np.abs(r.aov[term] - alone).max() <= SUM_TOLERANCE, term
        assert alone.max() > 0.01 or (term == "specular" and model == "lambert"), term


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("fog", (
    {"mode": "linear", "front": 3, "back": 7, "color": [0.5, 0.55, 0.6]},
    {"mode": "exp2", "density": 0.3, "color": [0.6, 0.5, 0.4]},
    {"mode": "linear", "front": 3, "back": 7, "apply": "cue"},
))
def test_fog_is_its_own_term_and_scales_the_others(shading, fog):
    r = render(scene_dict("blinn-phong", shading, fog))
    assert_sums_to_colour(r)
    covered = r.face >= 0
    if fog.get("apply") == "cue":
        # Depth cueing scales diffuse and specular only; there is no fog colour.
        assert not r.aov["fog"].any()
        assert np.allclose(r.aov["emission"][covered], [0.05, 0.02, 0.01], rtol=0, atol=1e-15)
        return
    # Blend: emission is f e and fog (1 - f) fog_color with the same f, so they add up to 1.
    f_emission = r.aov["emission"][covered][:, 0] / 0.05
    f_fog = 1.0 - r.aov["fog"][covered][:, 0] / fog["color"][0]
    assert np.abs(f_emission - f_fog).max() < 1e-12
    assert f_fog.min() < 0.9 and f_fog.max() > 0.1  # the fog varies across the image
    assert not r.aov["fog"][~covered].any()  # the background is not fogged


@pytest.mark.parametrize("shading", SHADINGS)
def test_per_light_terms_are_the_light_alone(shading):
    d = scene_dict("phong", shading)
    per_light = [f"{t}@{i}" for i in range(3) for t in ("ambient", "diffuse", "specular")]
    r = render(d, aovs=ALL_TERMS + tuple(per_light))
    covered = r.face >= 0
    for t in ("diffuse", "specular"):
        assert np.abs(sum(r.aov[f"{t}@{i}"] for i in range(3)) - r.aov[t]).max() <= SUM_TOLERANCE
    # ambient = ka Ia_global + the lights' ambient terms.
    global_ambient = np.array([0.3, 0.25, 0.2]) * 0.1
    rest = r.aov["ambient"] - sum(r.aov[f"ambient@{i}"] for i in range(3))
    assert np.abs(rest[covered] - global_ambient).max() <= SUM_TOLERANCE
    for i in range(3):
        alone = copy.deepcopy(d)
        alone["lights"] = [d["lights"][i]]
        one = render(alone, aovs=("ambient", "diffuse", "specular"))
        for t in ("diffuse", "specular"):
            assert np.abs(r.aov[f"{t}@{i}"] - one.aov[t]).max() <= SUM_TOLERANCE, (t, i)
            assert r.aov[f"{t}@{i}"].max() > 0.01, (t, i)
        assert np.abs(r.aov[f"ambient@{i}"] + global_ambient * covered[..., None] - one.aov["ambient"]).max() \
            <= SUM_TOLERANCE


def test_a_light_the_plan_drops_has_zero_terms():
    d = scene_dict("phong")
    d["lights"].append({"type": "point", "position": [0, 2, 2], "color": [0, 0, 0]})  # reaches nothing
    r = render(d, aovs=("diffuse@3", "specular@3", "ambient@3", "diffuse"))
    assert [lp["kept"] for lp in r.stats["plan"]["lights"]] == [True, True, True, False]
    assert not r.aov["diffuse@3"].any() and not r.aov["specular@3"].any() and not r.aov["ambient@3"].any()
    assert r.aov["diffuse"].max() > 0.2


def test_a_light_index_the_scene_does_not_have_is_a_scene_error():
    with pytest.raises(rz.SceneError, match=r"AOV 'diffuse@3': the scene has lights 0 to 2"):
        render(scene_dict(), aovs=("diffuse@3",))
    with pytest.raises(ValueError, match="unknown AOV 'diffuse@x'"):
        aov_names("diffuse@x")
    with pytest.raises(ValueError, match="unknown AOV 'fog@0'"):
        aov_names("fog@0")  # fog is no light's
    assert split_term("specular@12") == ("specular", 12) and split_term("depth") is None


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("samples, coverage", ((1, 1), (2, 1), (1, 4)))
def test_abuffer_terms_composite_with_the_colours_weights(shading, samples, coverage):
    d = scene_dict("blinn-phong", shading, fog={"mode": "exp", "density": 0.1, "color": [0.4, 0.4, 0.5]},
                   visibility="abuffer", samples=samples, coverage=coverage, layers=4)
    d["materials"]["glass"] = {"model": "phong", "diffuse": [0.2, 0.4, 0.8], "specular": [0.8, 0.8, 0.8],
                               "shininess": 60, "opacity": 0.4, "emission": [0.0, 0.02, 0.05]}
    d["materials"]["curved"] = {"diffuse": [0.9, 0.9, 0.2], "transparency": {"min": 0.2, "max": 0.8, "power": 2.0}}
    d["objects"][0]["material"] = "glass"
    d["objects"][1]["material"] = "curved"
    r = render(d)
    assert r.stats["plan"]["visibility"] == "abuffer"
    assert_sums_to_colour(r)
    # The background shows through the glass: partly in covered pixels.
    background = r.aov["background"][..., 0] / 0.1
    assert ((background > 0.05) & (background < 0.95) & (r.face >= 0)).sum() > 20
    assert r.aov["specular"].max() > 0.01 and r.aov["fog"].max() > 0.02


@pytest.mark.parametrize("visibility", ("zbuffer", "scanline", "raycast"))
@pytest.mark.parametrize("samples", (1, 3))
def test_every_visibility_path_and_supersampling(visibility, samples):
    r = render(scene_dict("cook-torrance", "phong", visibility=visibility, samples=samples))
    assert_sums_to_colour(r)
    assert r.aov["diffuse"].shape == (36, 48, 3)
    # Supersampled edges blend the background into covered pixels.
    if samples > 1:
        share = r.aov["background"][..., 0] / 0.1
        assert ((share > 0.05) & (share < 0.95)).sum() > 10


@pytest.mark.parametrize("visibility", ("zbuffer", "abuffer", "raycast"))
def test_terms_sum_with_shadows(visibility):
    """A spot that casts shadows (scenes/shadows.toml): the shadow maps (the
    rasterizing passes) or the shadow rays (the ray cast) scale the light's
    terms as they scale the colour, so the terms still sum to it."""
    scene = rz.load_scene(Path(__file__).resolve().parents[1] / "scenes" / "shadows.toml")
    names = ALL_TERMS + ("diffuse@0", "specular@0")
    r = rz.render(scene, aovs=names, width=96, height=60, visibility=visibility, shadow_map_size=256)
    assert r.stats["shadows"] if visibility != "raycast" else True
    assert_sums_to_colour(r)
    # The spot's share is shadowed: its diffuse is zero on part of the lit floor.
    floor = r.aov["diffuse@0"][40:, :, 0]
    assert (floor > 0.05).sum() > 50 and ((floor < 1e-6) & (r.aov["ambient"][40:, :, 0] > 0)).sum() > 20


@pytest.mark.parametrize("shading", SHADINGS)
def test_float32_shading_sums_to_float32_rounding(shading):
    r = render(scene_dict("blinn-phong-normalized", shading, shading_precision="float32"))
    assert_sums_to_colour(r, tolerance=2e-6)
    assert np.abs(term_sum(r) - r.rgb).max() > 0  # float32 terms: not the float64 bits


def test_no_lights_and_no_objects():
    d = scene_dict("phong")
    d["lights"] = []
    r = render(d, aovs=ALL_TERMS)
    assert_sums_to_colour(r)
    assert not r.aov["diffuse"].any() and not r.aov["specular"].any() and r.aov["ambient"].max() > 0.02
    d["objects"] = []
    r = render(d, aovs=ALL_TERMS)
    assert_sums_to_colour(r)
    assert np.all(r.aov["background"] == [0.1, 0.12, 0.15])


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("visibility", ("zbuffer", "abuffer"))
def test_the_numpy_backend_agrees(shading, visibility):
    d = scene_dict("phong-normalized", shading, fog={"mode": "linear", "front": 3, "back": 8, "color": [0.5] * 3},
                   visibility=visibility)
    d["materials"]["glass"] = {"diffuse": [0.2, 0.4, 0.8], "opacity": 0.5}
    d["objects"][1]["material"] = "glass"
    names = ALL_TERMS + ("diffuse@1", "specular@0")
    a = render(d, aovs=names)
    b = render(d, aovs=names, backend="numpy")
    for name in names:
        assert np.abs(a.aov[name] - b.aov[name]).max() <= SUM_TOLERANCE, name


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("visibility", ("zbuffer", "abuffer"))
def test_asking_for_terms_leaves_the_image_as_it_is(shading, visibility):
    # With the terms the opaque passes resolve fragments first instead of the
    # fused pass: the same bits (tests/test_fused_shading.py), checked here too.
    d = scene_dict("phong", shading, visibility=visibility)
    plain = rz.render(rz.scene_from_dict(d))
    with_terms = render(d)
    assert np.array_equal(plain.rgb, with_terms.rgb)
    assert plain.terms == {} and set(plain.aov) == {"depth", "face"}
    assert list(with_terms.terms) == list(ALL_TERMS)


def test_two_sided_back_faces_use_their_back_terms():
    d = scene_dict("phong", "gouraud")
    d["materials"]["back"] = {"diffuse": [0.1, 0.8, 0.1], "emission": [0.0, 0.1, 0.0], "two_sided": True}
    d["materials"]["m"]["two_sided"] = True
    d["objects"] = [{"mesh": "plane", "size": 3, "divisions": 3, "material": "m", "back_material": "back",
                     "transform": {"rotate": [70, 0, 0]}}]
    d["camera"] = {"position": [0, -2.5, 3], "look_at": [0, 0, 0]}
    for shading in SHADINGS:
        r = render(d, shading=shading)
        assert_sums_to_colour(r)
        covered = r.face >= 0
        assert covered.sum() > 100
        # Whichever side shows, its own emission: front (0.05, 0.02, 0.01) or back (0, 0.1, 0).
        e = r.aov["emission"][covered]
        assert np.all(np.isclose(e, [0.05, 0.02, 0.01]).all(axis=1) | np.isclose(e, [0.0, 0.1, 0.0]).all(axis=1))


def test_the_memory_estimate_counts_the_term_images():
    from rasterizer import memory

    scene = rz.scene_from_dict(scene_dict(width=200, height=100))
    base = memory.estimate(scene)
    one = memory.estimate(scene, aovs=("diffuse",))
    six = memory.estimate(scene, aovs=ALL_TERMS)
    assert "lighting-term AOVs" not in dict(base.parts)
    assert dict(one.parts)["lighting-term AOVs"] == (200 * 100 * (memory.TERMS_SAMPLE_BYTES + memory.TERM_AOV_BYTES)
                                                     + memory.TERMS_CHUNK_BYTES)
    assert six.total - one.total == 5 * 200 * 100 * memory.TERM_AOV_BYTES
    assert memory.estimate(scene, aovs="diffuse@0,depth").total == one.total
    # With the A-buffer, one term's compositing layers besides.
    ab = rz.scene_from_dict(scene_dict(width=200, height=100, visibility="abuffer", layers=4))
    parts, plain = dict(memory.estimate(ab, aovs=("diffuse",)).parts), dict(memory.estimate(ab).parts)
    assert parts["A-buffer"] - plain["A-buffer"] == 200 * 100 * 5 * memory.ABUFFER_TERM_LAYER_BYTES


@pytest.mark.parametrize("case", ("zbuffer phong 1200x1200 six lighting-term AOVs",
                                  "abuffer 500x500 8 layers, 12 sheets, six lighting-term AOVs"))
def test_the_estimate_bounds_the_measured_peak_with_term_aovs(case):
    # As tests/test_memory.py: benchmarks/memory.py measures one fresh process's peak.
    import json
    import subprocess
    import sys
    from pathlib import Path

    from benchmarks.memory import CASES

    index = [c[0] for c in CASES].index(case)
    out = subprocess.run([sys.executable, "-m", "benchmarks.memory", "--case", str(index)],
                         cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, timeout=300, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    bound, peak = row["estimate"], row["peak"]
    assert peak > 150 << 20, row
    assert bound >= peak, row
    assert bound <= 2 * peak + (32 << 20), row


@pytest.mark.parametrize("shading", SHADINGS)
def test_lighting_in_chunks_gives_the_same_bits(shading, monkeypatch):
    from rasterizer.shading import terms

    d = scene_dict("blinn-phong", shading)
    whole = render(d)
    monkeypatch.setattr(terms, "CHUNK_POINTS", 37)  # many chunks, one not full
    chunked = render(d)
    for name in ALL_TERMS:
        assert np.array_equal(whole.aov[name], chunked.aov[name]), name


def test_term_aovs_load_no_kernel_inside_the_timed_stages():
    # tests/test_warmup_coverage.py's fresh-process check, with the term AOVs asked for:
    # the opaque passes then run their fragment kernels and the A-buffer its compositing
    # once per term, all loaded by the warm-up.
    import json
    import subprocess
    import sys
    from pathlib import Path

    from tests.test_warmup_coverage import SCRIPT

    call = "shading_precision=precision)"
    assert SCRIPT.count(call) == 1
    script = SCRIPT.replace(call, f"shading_precision=precision, aovs={ALL_TERMS + ('diffuse@0',)!r})")
    cases = [["two_sided", vis, mode, precision] for precision in ("float64", "float32")
             for vis in ("zbuffer", "scanline") for mode in SHADINGS]
    cases += [["transparency", "abuffer", mode, "float64"] for mode in SHADINGS]
    proc = subprocess.run([sys.executable, "-c", script, json.dumps(cases)], cwd=Path(__file__).resolve().parents[1],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == []


# --------------------------------------------------------------------------- the command line


def test_the_command_line_writes_float_term_files(tmp_path, capsys):
    from rasterizer.cli import main
    from rasterizer.image.pfm import read_pfm

    root = Path(__file__).resolve().parents[1]
    scene = str(root / "scenes" / "lights.toml")  # three lights, Gouraud shading
    names = ALL_TERMS + ("diffuse@0", "specular@2")
    out = tmp_path / "lights.npy"
    assert main(["render", scene, "-o", str(out), "--size", "64x40", "--aov", ",".join(names), "--quiet"]) == 0
    image = np.load(out)
    terms = {n: np.load(tmp_path / f"lights.{n}.npy") for n in names}
    assert all(t.dtype == np.float32 and t.shape == (40, 64, 3) for t in terms.values())
    # float32 files of float64 values: the sum to float32 rounding.
    assert np.abs(sum(terms[n].astype(np.float64) for n in ALL_TERMS) - image).max() < 1e-6
    assert terms["diffuse"].max() > 0.3 and terms["diffuse@0"].max() > 0.1 and terms["specular@2"].max() > 0.01
    # Beside a PNG the terms are PFM (linear, not clipped or encoded); depth stays a PNG.
    png = tmp_path / "lights.png"
    assert main(["render", scene, "-o", str(png), "--size", "64x40", "--aov", "depth,diffuse,specular@2",
                 "--quiet"]) == 0
    assert (tmp_path / "lights.depth.png").exists()
    assert np.array_equal(read_pfm(tmp_path / "lights.diffuse.pfm"), terms["diffuse"])
    assert np.array_equal(read_pfm(tmp_path / "lights.specular@2.pfm"), terms["specular@2"])
    assert not (tmp_path / "lights.diffuse.png").exists()


def test_the_command_line_names_bad_term_aovs(tmp_path, capsys):
    from rasterizer.cli import main

    scene = str(Path(__file__).resolve().parents[1] / "scenes" / "lights.toml")
    out = tmp_path / "o.png"
    assert main(["render", scene, "-o", str(out), "--aov", "difuse"]) == 2
    err = capsys.readouterr().err
    assert "unknown AOV 'difuse' (did you mean 'diffuse'?)" in err and "ambient/diffuse/specular@N" in err
    assert main(["render", scene, "-o", str(out), "--size", "16x10", "--aov", "diffuse@3"]) == 65
    err = capsys.readouterr().err
    assert "AOV 'diffuse@3': the scene has lights 0 to 2" in err and "Traceback" not in err
    assert not out.exists()


def test_the_help_lists_the_terms(capsys):
    from rasterizer.cli import main

    main(["render", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "emission,ambient,diffuse,specular,fog,background" in help_text and "ambient/diffuse/specular@N" in help_text


def test_cli_term_choices_match_the_library():
    from rasterizer import cli
    from rasterizer.shading.aov import LIGHT_TERM_NAMES

    assert cli.TERM_CHOICES == TERM_NAMES and cli.LIGHT_TERM_CHOICES == LIGHT_TERM_NAMES
