"""Run the hard-case catalogue on every visibility path and backend.

Each case's expectation is computed here from its input -- by the exact
oracle (`tests/exact_oracle.py`), a ray cast, or the closed form stored in
the case -- never taken from the renderer. The Numba traps of DESIGN
section 7 (no fastmath where coverage or depth is decided, int64 fixed
point, guarded divisions, NUMBA_DISABLE_JIT equivalence) are at the end.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from tests import exact_oracle as eo
from tests.hard_cases import catalogue as cat
from tests.hard_cases.runner import (
    BACKENDS, COMBO_IDS, COMBOS, oracle_of_screen, render_pixels, shading_tables, visible,
)

pytestmark = [pytest.mark.stability, pytest.mark.usefixtures("one_numba_thread")]

REPO = Path(__file__).resolve().parents[2]


#: Exact depth gaps below this may be resolved either way by float64 depth
#: (the catalogue is designed to have none; the test says so if one appears).
DEPTH_RESOLUTION = 2.0 ** -44


def of_kind(kind, *, expect=None, exclude=()):
    return [c for c in cat.CASES if c.kind == kind and (expect is None or c.data.get("expect") in expect)
            and c.data.get("expect") not in exclude]


def names(cases):
    return [c.name for c in cases]


# -- screen cases: the exact oracle on every path and backend ------------------


def windows(c):
    d = c.data
    return d.get("windows") or [(0, 0, d["width"], d["height"])]


@lru_cache(maxsize=None)
def oracle(name):
    """Per window: the oracle's image of the case."""
    c = cat.by_name(name)
    d = c.data
    return [eo.rasterize(d["triangles"], w, h, d.get("depths"), col0=c0, row0=r0) for c0, r0, w, h in windows(c)]


def oracle_full(name):
    """The oracle on the whole image (for the hand-derived facts)."""
    c = cat.by_name(name)
    d = c.data
    if d.get("windows"):
        return None
    return oracle(name)[0]


SCREEN = of_kind("screen")


@pytest.mark.parametrize("case", SCREEN, ids=names(SCREEN))
def test_oracle_agrees_with_the_hand_derivation(case):
    """The facts stated in the catalogue by hand, checked on the oracle itself."""
    d = case.data
    imgs = oracle(case.name)
    by_window = list(zip(windows(case), imgs))

    def lookup(col, row):
        for (c0, r0, w, h), img in by_window:
            if c0 <= col < c0 + w and r0 <= row < r0 + h:
                return img.ids[row - r0][col - c0]
        raise AssertionError(f"pixel {(col, row)} is in no checked window")

    for spot in d.get("pixels_in", ()):
        got = lookup(spot[0], spot[1])
        assert got >= 0, f"oracle leaves {spot[:2]} empty"
        if len(spot) == 3:
            assert got == spot[2], f"oracle gives {spot[:2]} to {got}, not {spot[2]}"
    for spot in d.get("pixels_out", ()):
        assert lookup(*spot) < 0, f"oracle covers {spot}"
    full = oracle_full(case.name)
    if "covered" in d:
        assert (full.ids_array() >= 0).sum() == d["covered"]
    if "max_count" in d:
        assert full.count_array().max() <= d["max_count"]
    for img in imgs:
        assert not img.ambiguous_array(DEPTH_RESOLUTION).any(), "a depth gap float64 may not resolve"


@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@pytest.mark.parametrize("case", SCREEN, ids=names(SCREEN))
def test_screen_case(case, combo):
    path, backend = combo
    d = case.data
    ids, depth = render_pixels(d["triangles"], d.get("depths"), d["width"], d["height"], path, backend)
    for (c0, r0, w, h), img in zip(windows(case), oracle(case.name)):
        got = ids[r0 : r0 + h, c0 : c0 + w]
        np.testing.assert_array_equal(got, img.ids_array(), err_msg=f"window {(c0, r0, w, h)}")
        want = img.depth_array()
        cov = got >= 0
        np.testing.assert_allclose(depth[r0 : r0 + h, c0 : c0 + w][cov], want[cov], rtol=0, atol=1e-12)
    assert np.isinf(depth[ids < 0]).all()
    if "max_count" in d:
        count = np.zeros_like(ids)
        for t in d["triangles"]:
            one, _ = render_pixels([t], None, d["width"], d["height"], path, backend)
            count += one >= 0
        assert count.max() <= d["max_count"]
        np.testing.assert_array_equal(count > 0, ids >= 0)


# -- clip cases: non-finite input ----------------------------------------------

CLIP = of_kind("clip")


def clip_screen(c):
    from rasterizer.geometry.clipping import clip_triangles
    from rasterizer.frontend.setup import setup_triangles

    d = c.data
    with np.errstate(all="ignore"):
        clipped = clip_triangles(np.asarray(d["clip"], dtype=np.float64), np.asarray(d["faces"], dtype=np.int64))
        return setup_triangles(clipped, d["width"], d["height"])


@pytest.mark.parametrize("combo", COMBOS, ids=COMBO_IDS)
@pytest.mark.parametrize("case", CLIP, ids=names(CLIP))
def test_clip_case(case, combo):
    d = case.data
    screen = clip_screen(case)
    for arr in (screen.x, screen.y, screen.area, screen.bias, screen.bbox):
        assert arr.dtype == np.int64
    assert np.isfinite(screen.z).all() and np.isfinite(screen.inv_w).all()
    ids, depth = visible(screen, *combo)
    # The finite triangle is the only one left; the oracle sees just it.
    img = eo.rasterize(d["finite"], d["width"], d["height"])
    expected = img.ids_array() >= 0
    np.testing.assert_array_equal(ids >= 0, expected)
    finite_face = [i for i, f in enumerate(d["faces"]) if np.isfinite(np.asarray(d["clip"])[f]).all()]
    assert set(np.unique(ids[ids >= 0])) <= set(finite_face)


# -- scene cases ----------------------------------------------------------------


def scene_of(c):
    return rz.scene_from_dict(c.data["scene"])


def scene_combos(c):
    if c.area == "transparency":
        return [("abuffer", b) for b in BACKENDS]
    return list(COMBOS)


SCENE = of_kind("scene", exclude=("raises",))
SCENE_PARAMS = [pytest.param(c, p, b, id=f"{c.name}-{p}-{b}") for c in SCENE for p, b in scene_combos(c)]


@lru_cache(maxsize=None)
def scene_oracle(name):
    """The renderer's own clipped screen triangles through the oracle: (image, face ids)."""
    from rasterizer.pack import pack_scene
    from rasterizer.pipeline import screen_triangles

    scene = scene_of(cat.by_name(name))
    screen = screen_triangles(scene)
    img, ids = oracle_of_screen(screen)
    faces = pack_scene(scene).triangle_face
    return img, np.where(ids >= 0, faces[np.maximum(ids, 0)], -1)


def pixel_ray_hits(view_triangles, width, height, fov, near, far, offsets):
    """Per pixel and offset: does the ray through (col + 0.5 + dx, row + 0.5 + dy)
    hit one of the triangles between the near and far planes? (Moller-Trumbore.)"""
    t = math.tan(math.radians(fov) / 2)
    aspect = width / height
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    out = []
    for dx, dy in offsets:
        ndc_x = 2 * (cols + dx) / width - 1
        ndc_y = 1 - 2 * (rows + dy) / height
        d = np.stack([ndc_x * t * aspect, ndc_y * t, -np.ones_like(ndc_x)], axis=-1)
        hit = np.zeros(cols.shape, dtype=bool)
        for tri in view_triangles:
            a, b, c = (np.asarray(v, dtype=np.float64) for v in tri)
            e1, e2 = b - a, c - a
            p = np.cross(d, e2)
            det = p @ e1
            with np.errstate(all="ignore"):
                inv = 1.0 / det
                s = -a  # ray origin is the eye (0, 0, 0)
                u = (p @ s) * inv
                q = np.cross(s, e1)
                v = (d @ q) * inv
                dist = (q @ e2) * inv
            # d has z = -1, so the hit's view-space depth -z is dist itself.
            hit |= (np.abs(det) > 1e-300) & (u >= 0) & (v >= 0) & (u + v <= 1) & (dist >= near) & (dist <= far)
        out.append(hit)
    return np.stack(out)


def render(c, path, backend):
    with np.errstate(divide="raise", invalid="raise", over="raise"):  # no floating-point exception anywhere in the pipeline
        try:
            return rz.render(scene_of(c), visibility=path, backend=backend)
        except FloatingPointError as exc:
            pytest.fail(f"{c.name}: a floating-point exception (overflow, 0/0, invalid) inside render: {exc}")


@pytest.mark.parametrize("case, path, backend", SCENE_PARAMS)
def test_scene_case(case, path, backend):
    d = case.data
    r = rz.render(scene_of(case), visibility=path, backend=backend)
    assert np.isfinite(r.rgb).all()
    covered = r.face >= 0
    assert ((r.depth[covered] >= 0) & (r.depth[covered] <= 1)).all()
    assert np.isinf(r.depth[~covered]).all()
    expect = d["expect"]
    if expect == "oracle":
        img = eo.rasterize(d["screen"], r.face.shape[1], r.face.shape[0])
        np.testing.assert_array_equal(r.face, img.ids_array())
        if "covered" in d:
            assert covered.sum() == d["covered"]
    elif expect == "covered_once":
        img, faces = scene_oracle(case.name)
        assert (img.count_array() == 1).all(), "the clipped screen triangles do not cover each pixel exactly once"
        np.testing.assert_array_equal(r.face, faces)
    elif expect == "ray":
        cam = d["scene"]["camera"]
        m = 0.05
        hits = pixel_ray_hits(d["view_triangles"], r.face.shape[1], r.face.shape[0], cam.get("fov", 45.0),
                              cam.get("near", 0.1), cam.get("far", 100.0), [(0, 0), (m, 0), (-m, 0), (0, m), (0, -m)])
        clear_hit, clear_miss = hits.all(axis=0), ~hits.any(axis=0)
        assert clear_hit.any(), "the case should show the triangle somewhere"
        assert covered[clear_hit].all(), "a pixel whose ray clearly hits is empty"
        assert not covered[clear_miss].any(), "a pixel whose ray clearly misses is drawn"
        if "max_count" in d:
            img, _ = scene_oracle(case.name)
            assert img.count_array().max() <= d["max_count"]
    elif expect == "empty":
        assert not covered.any()
    elif expect == "nearest":
        assert covered.all()
        assert (r.face == d["nearest_object"]).all()
    elif expect == "rgb":
        np.testing.assert_allclose(r.rgb, np.broadcast_to(d["rgb"], r.rgb.shape), rtol=0, atol=1e-12)
        if "dropped" in d:
            assert r.stats["dropped_fragments"] == d["dropped"]
            assert r.stats["overflow_pixels"] == d["overflow_pixels"]
    else:
        raise AssertionError(expect)


def test_scene_cases_raise_no_floating_point_exceptions():
    """The whole pipeline under np.errstate(all='raise') on every hard scene (NumPy backend)."""
    for c in SCENE:
        render(c, "zbuffer" if c.area != "transparency" else "abuffer", "numpy")


RAISES = of_kind("scene", expect=("raises",))


@pytest.mark.parametrize("case", RAISES, ids=names(RAISES))
def test_invalid_input_is_rejected(case):
    with pytest.raises(rz.SceneError):
        rz.scene_from_dict(case.data["scene"])


# -- shading cases ----------------------------------------------------------------

SHADE = of_kind("shade")
SHADE_PARAMS = [pytest.param(c, m, id=f"{c.name}-{m}") for c in SHADE for m in c.data["models"]]


@pytest.mark.parametrize("case, model", SHADE_PARAMS)
def test_shade_case(case, model):
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    d = case.data
    mats, lights = shading_tables(case, model)
    ga = d["ambient"]
    plain = python_function(shade_point)
    expected = np.asarray(d["expected"], dtype=np.float64)
    tol = dict(rtol=d.get("rtol", 1e-13), atol=d.get("atol", 1e-15))
    for p, n, want in zip(d["points"], d["normals"], expected):
        jitted = np.array(shade_point(*p, *n, mats, 0, lights, ga, ga, ga))
        with np.errstate(divide="raise", invalid="raise", over="raise"):  # underflow is the point of some cases
            scalar = np.array(plain(*p, *n, mats, 0, lights, ga, ga, ga), dtype=np.float64)
        assert np.isfinite(jitted).all() and np.isfinite(scalar).all()
        np.testing.assert_allclose(jitted, want, **tol)
        np.testing.assert_allclose(scalar, want, **tol)
    # The NumPy path: the same body on arrays (all points at once).
    P, N = np.asarray(d["points"], float), np.asarray(d["normals"], float)
    with np.errstate(divide="ignore", invalid="ignore"):
        arr = np.stack(plain(*P.T, *N.T, mats, 0, lights, ga, ga, ga), axis=1)
    np.testing.assert_allclose(arr, expected, **tol)


#: Shading cases float32 cannot decide (docs/hard-cases.md, "Float32 vs
#: float64"): two cosines 5e-8 apart are one float32 number.
FLOAT32_LIMITS = {"spot_cutoff_just_inside_outside"}
EPS32 = float(np.finfo(np.float32).eps)


def _float32_holds(case) -> bool:
    """Whether float32 keeps every input of a `shade` case (none flushed to 0)."""
    from tests.hard_cases.precision import _flushed

    d = case.data
    positions = [l.get(k, [0.0]) for l in d["lights"] for k in ("position", "direction")]
    return not _flushed([d["points"], d["normals"], *positions])


SHADE32_PARAMS = [p for p in SHADE_PARAMS if _float32_holds(p.values[0])]


@pytest.mark.parametrize("case, model", SHADE32_PARAMS)
def test_shade_case_in_float32(case, model):
    """The catalogue's shading cases in float32 shading (`shading.float32`),
    both backends: finite everywhere (the float32 guard values), and the
    case's value up to float32 rounding (16 ulps), except where float32
    cannot decide the case at all (FLOAT32_LIMITS: asserted to differ, so
    the list cannot go stale)."""
    from rasterizer.shading.float32 import float32_twin
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    d = case.data
    mats, lights = (t.astype(np.float32) for t in shading_tables(case, model))
    ga = np.float32(d["ambient"])
    jitted, plain = float32_twin(shade_point), python_function(float32_twin(shade_point))
    P, N = np.asarray(d["points"], np.float32), np.asarray(d["normals"], np.float32)
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        arr = np.stack(plain(*P.T, *N.T, mats, 0, lights, ga, ga, ga), axis=1)
    scalar = np.array([jitted(*p, *n, mats, 0, lights, ga, ga, ga) for p, n in zip(P, N)])
    assert arr.dtype == np.float32 and np.isfinite(arr).all() and np.isfinite(scalar).all()
    np.testing.assert_allclose(scalar, arr, rtol=4 * EPS32, atol=4 * EPS32)
    expected = np.asarray(d["expected"], dtype=np.float64)
    close = np.allclose(arr, expected, rtol=16 * EPS32, atol=16 * EPS32)
    assert close != (case.name in FLOAT32_LIMITS), (case.name, arr, expected)


LOBE = of_kind("lobe")


@pytest.mark.parametrize("case", LOBE, ids=names(LOBE))
def test_lobe_case(case):
    from rasterizer.jit import python_function
    from rasterizer.shading import models as md

    d = case.data
    fn = getattr(md, d["function"])
    calls = d["args"] if isinstance(d["args"], list) else [d["args"]]
    wants = d["expected"] if isinstance(d["expected"], list) else [d["expected"]]
    for args, want in zip(calls, wants):
        for f in (fn, python_function(fn)):
            got = float(f(*args))
            assert math.isfinite(got)
            assert got == pytest.approx(want, rel=d.get("rtol", 0), abs=d.get("atol", 0)), (f, args)


def test_catalogue_is_complete_and_documented():
    assert len(cat.CASES) >= 40
    assert len({c.name for c in cat.CASES}) == len(cat.CASES)
    for area in cat.AREAS:
        assert sum(c.area == area for c in cat.CASES) >= 5, area
    text = cat.markdown()
    for c in cat.CASES:
        assert f"`{c.name}`" in text and c.checks and c.why
    doc = REPO / "docs" / "hard-cases.md"
    assert doc.exists(), "generate docs/hard-cases.md with python -m tests.hard_cases.catalogue --markdown"
    assert doc.read_text().startswith(text), "docs/hard-cases.md is stale: regenerate it"


# -- Numba traps (DESIGN section 7) -----------------------------------------------


def dispatchers(module):
    return {name: obj for name, obj in vars(module).items() if hasattr(obj, "targetoptions") and hasattr(obj, "py_func")}


def test_no_fastmath_where_coverage_or_depth_is_decided():
    from rasterizer.visibility import abuffer_kernels as abuffer, raster_kernels as raster, scanline_kernels as scanline
    from rasterizer.visibility import edges

    seen = 0
    for module in (raster, scanline, abuffer, edges):
        for name, d in dispatchers(module).items():
            seen += 1
            assert not d.targetoptions.get("fastmath", False), f"{module.__name__}.{name} uses fastmath"
    assert seen >= 8


def test_fixed_point_is_int64_everywhere_coverage_is_decided():
    from rasterizer.visibility import raster_kernels as raster
    from rasterizer.visibility.scanline import tables_from_screen
    from tests.hard_cases.runner import screen_of_pixels

    c = cat.by_name("huge_fixed_point_coordinates")
    screen = screen_of_pixels(c.data["triangles"], c.data["depths"], 16, 16)
    for name in ("x", "y", "area", "bias", "bbox", "source"):
        assert getattr(screen, name).dtype == np.int64, name
    # Coordinates of 2^27 units: the doubled area (an edge-function product)
    # is beyond int32 and even beyond float64's 2^53 exact integers.
    assert np.abs(screen.x).max() >= 2**26 and screen.area.max() > 2**53
    et, pt = tables_from_screen(screen)
    for name in ("first_row", "last_row", "num", "den", "step", "polygon", "bucket"):
        assert getattr(et, name).dtype == np.int64, name
    assert pt.x.dtype == np.int64 and pt.area.dtype == np.int64
    # The compiled z-buffer fill took int64 arrays (no silent downcast).
    visible(screen, "zbuffer", "numba")
    import numba

    sigs = raster.zbuffer_fill.signatures
    assert sigs
    for sig in sigs:  # zbuffer_fill(x, y, z, area, bias, bbox, ...)
        for k in (0, 1, 3, 4, 5):
            assert sig[k].dtype == numba.types.int64, (k, sig[k])


def test_zero_area_after_snapping_is_dropped_before_any_division():
    from tests.hard_cases.runner import screen_of_pixels

    c = cat.by_name("zero_area_after_snapping")
    screen = screen_of_pixels(c.data["triangles"], None, 12, 12)
    assert len(screen) == 0  # so depth's / area and 1 / (sum of weights) never see 0
    with np.errstate(all="raise"):
        for combo in COMBOS:
            ids, _ = visible(screen, *combo)
            assert (ids < 0).all()


def test_shading_zero_over_zero_is_guarded_on_arrays():
    """Zero normal, point at the eye, light at the point: the array path
    raises no 0/0 or x/0 at all (every division is floored)."""
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    plain = python_function(shade_point)
    for name in ("zero_normal", "point_at_the_eye", "light_at_surface_d_zero", "light_opposite_view"):
        c = cat.by_name(name)
        for model in c.data["models"]:
            mats, lights = shading_tables(c, model)
            P, N = np.asarray(c.data["points"], float), np.asarray(c.data["normals"], float)
            with np.errstate(divide="raise", invalid="raise"):
                out = np.stack(plain(*P.T, *N.T, mats, 0, lights, 0.5, 0.5, 0.5), axis=1)
            assert np.isfinite(out).all(), (name, model)


JIT_SAMPLE = ["diagonal_through_centres", "huge_fixed_point_coordinates", "interpenetration_tie_on_centre_column",
              "cyclic_overlap_three_bars", "coplanar_sloped_overlap", "micro_pair_sharing_edge_through_centre"]

_NOJIT_SCRIPT = """
import json, sys, hashlib
import numpy as np
from tests.hard_cases import catalogue as cat
from tests.hard_cases.runner import render_pixels
out = {}
for name in sys.argv[1:]:
    d = cat.by_name(name).data
    for path in ("zbuffer", "scanline", "abuffer"):
        ids, depth = render_pixels(d["triangles"], d.get("depths"), d["width"], d["height"], path, "numba")
        out[f"{name}/{path}"] = [ids.tolist(), depth.tobytes().hex()]
import numba
out["_disabled"] = bool(numba.config.DISABLE_JIT)
print(json.dumps(out))
"""


def test_disable_jit_gives_the_same_bits():
    """The Numba kernels run as plain Python under NUMBA_DISABLE_JIT=1 and give
    bit-identical ids and depths on a sample of hard cases."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)}
    proc = subprocess.run([sys.executable, "-c", _NOJIT_SCRIPT, *JIT_SAMPLE], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got.pop("_disabled") is True
    for key, (ids, depth_hex) in got.items():
        name, path = key.split("/")
        d = cat.by_name(name).data
        want_ids, want_depth = render_pixels(d["triangles"], d.get("depths"), d["width"], d["height"], path, "numba")
        np.testing.assert_array_equal(np.asarray(ids), want_ids, err_msg=key)
        assert want_depth.tobytes().hex() == depth_hex, key


def test_thread_count_does_not_change_the_bits():
    """The parallel kernels give the same ids and depths on 1 and 2 threads
    (one writer per pixel: bands of rows)."""
    import numba

    from tests.hard_cases.runner import PATHS

    before = numba.get_num_threads()
    try:
        for name in JIT_SAMPLE + ["long_edge_8000_rows", "nested_polygons_one_scanline"]:
            d = cat.by_name(name).data
            for path in PATHS:
                runs = []
                for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
                    numba.set_num_threads(threads)
                    runs.append(render_pixels(d["triangles"], d.get("depths"), d["width"], d["height"], path, "numba"))
                np.testing.assert_array_equal(runs[0][0], runs[1][0], err_msg=f"{name} {path}")
                assert runs[0][1].tobytes() == runs[1][1].tobytes(), f"{name} {path}"
    finally:
        numba.set_num_threads(before)
