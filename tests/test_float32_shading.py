"""Float32 shading (`[render] shading_precision = "float32"`, `shading.float32`).

What must hold: the lighting really runs in float32 (no value of the twins
is typed float64); geometry is untouched (the same faces and depths); the
image is the float64 one up to float32 rounding, amplified at most by the
specular exponent; both backends agree to a few float32 ulps; the guards
that keep degenerate inputs finite still work in float32; a constant that
float32 cannot hold is an error, never a silent change."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.shading.float32 import _float32_code, float32_twin, for_precision, to_float32
from rasterizer.jit import python_function
from rasterizer.plan import plan
from rasterizer.scene.errors import SceneError
from rasterizer.shading import models as md

ROOT = Path(__file__).resolve().parents[1]
EPS32 = float(np.finfo(np.float32).eps)  # 2^-23

SCENES = ["teapot", "two_sided", "fog", "spotlight", "lights", "attenuation", "metal_vs_plastic", "phong_vs_blinn",
          "transparency"]


def _max_shininess(scene) -> float:
    return max([m.shininess for m in scene.materials.values()] + [0.0])


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_float32_image_is_the_float64_one_up_to_float32_rounding(name, shading):
    """The error bound: each lighting step rounds to float32 (relative eps),
    and the specular lobe x^n multiplies the base's relative error by n, so
    the error grows like eps (n + a constant number of steps). Measured on
    these scenes: at most 0.2 eps (n + 32); asserted: 4 eps (n + 32).
    Rendered with every term evaluated (`prune=False`; pruning gives the
    same bits, tests/test_plan.py)."""
    scene = rz.load_scene(ROOT / "scenes" / f"{name}.toml")
    w, h = scene.render.width // 4, scene.render.height // 4
    a = rz.render(scene, width=w, height=h, shading=shading, prune=False)
    b = rz.render(scene, width=w, height=h, shading=shading, shading_precision="float32", prune=False)
    assert (a.face >= 0).mean() > 0.05  # something was drawn
    np.testing.assert_array_equal(a.face, b.face)  # geometry, coverage and depth stay float64 / int64
    np.testing.assert_array_equal(a.depth, b.depth)
    assert np.isfinite(b.rgb).all()
    error = np.abs(a.rgb - b.rgb) / np.maximum(np.abs(a.rgb), 1.0)
    bound = 4 * EPS32 * (_max_shininess(scene) + 32)
    assert error.max() <= bound, (error.max(), bound)
    assert error.max() > 0  # it did shade in float32: float64 would be exact
    assert b.stats["settings"]["shading_precision"] == "float32"


@pytest.mark.parametrize("name", ["spotlight", "lights", "fog", "metal_vs_plastic", "two_sided"])
@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_float32_backends_agree_to_a_few_ulps(name, shading):
    """The same float32 operations in the same order; only libm's powf and
    expf (Numba) and NumPy's may differ, by an ulp or so per call. Every
    term compiled in (`prune=False`), as above."""
    scene = rz.load_scene(ROOT / "scenes" / f"{name}.toml")
    w, h = scene.render.width // 4, scene.render.height // 4
    a = rz.render(scene, width=w, height=h, shading=shading, shading_precision="float32", prune=False)
    b = rz.render(scene, width=w, height=h, shading=shading, shading_precision="float32", backend="numpy", prune=False)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=8 * EPS32, atol=8 * EPS32)


def test_float32_is_reported_in_the_plan():
    scene = rz.load_scene(ROOT / "scenes" / "teapot.toml")
    r = rz.render(scene, width=32, height=24, shading_precision="float32")
    assert r.stats["plan"]["shading_precision"] == "float32"
    assert "lit in float32" in str(plan(rz.scene_from_dict({"render": {"shading_precision": "float32"}})))


def test_a_shading_precision_the_renderer_lacks_is_a_scene_error():
    with pytest.raises(SceneError) as e:
        rz.scene_from_dict({"render": {"shading_precision": "float16"}})
    text = str(e.value)
    assert "render.shading_precision" in text and "float32" in text


# -- the twins compute in float32 ---------------------------------------------

TYPES_SCRIPT = r"""
import json
import numpy as np
from rasterizer.shading import float32 as f32
from rasterizer.shading import shade_kernels as k
from rasterizer.shading.illumination import illuminate
from rasterizer.shading.tables import ENV_COLUMNS, LIGHT_COLUMNS, MATERIAL_COLUMNS

f = np.float32
mats = np.zeros((1, MATERIAL_COLUMNS), f)
lights = np.zeros((1, LIGHT_COLUMNS), f)
env = np.zeros(ENV_COLUMNS, f)
# A run-time variant (every kernel takes it so): every term's code is compiled.
f32.float32_twin(illuminate)(f(0), f(0), f(-1), f(0), f(0), f(1), mats, 0, lights, f(0.1), f(0.1), f(0.1), env, 1023)
# With per-light shadow factors (`shadow`), as the ray cast's shadow rays pass them.
f32.float32_twin(illuminate)(f(0), f(0), f(-1), f(0), f(0), f(1), mats, 0, lights, f(0.1), f(0.1), f(0.1), env, 2047,
                             np.ones(1, f))
from rasterizer.shading.bundles import Lighting, no_shadows
lighting = Lighting(mats, lights, np.zeros(3, f), env, *no_shadows(f))
# The batched drivers (Gouraud's per-vertex lighting, the Phong passes' batches).
buffers = f32.float32_twin(k.batch_buffers)()
# A pixel's surface point, from float64 barycentrics (the resolve's).
f32.float32_twin(k.surface_point)(0.2, 0.3, 0.5, tuple([f(0)] * 18), f(1), buffers[0], 0)
rows = np.zeros(k.CHUNK, np.int64)
f32.float32_twin(k.light_batch)(3, *buffers[:3], rows, rows.copy(), rows, lighting, 1023, np.zeros((k.CHUNK, 3)))
report = {}
for body, twin in f32._twins.items():
    for sig, compiled in getattr(twin, "overloads", {}).items():
        wide = sorted({f"{name}: {ty}" for name, ty in compiled.type_annotation.typemap.items() if "float64" in str(ty)})
        report[f"{body.__module__}.{body.__qualname__} {sig}"] = wide
print(json.dumps(report))
"""


def test_no_value_in_the_lighting_twins_is_float64(tmp_path):
    """Compiled from source (an empty Numba cache) so Numba's type
    annotations exist. Every lighting leaf's twin is typed float32
    throughout; the per-pixel driver holds float64 only in the barycentric
    weights it is given (the resolve's), which it converts first."""
    # Types are inferred before LLVM optimizes anything: at NUMBA_OPT=0 the
    # same annotations come out of a much shorter compile.
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), NUMBA_OPT="0")
    proc = subprocess.run([sys.executable, "-c", TYPES_SCRIPT], cwd=ROOT, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    names = {key.split(" ")[0] for key in report}
    for leaf in ("illumination.illuminate", "models.unit", "models.lobe_power", "models.ggx_smith_lobe",
                 "models.beckmann_smith_lobe", "fog.fog_factor",
                 "shading.lighting_kernels.light_points", "shading.lighting_kernels._unit_pass", "shading.shade_kernels.light_batch",
                 "shading.shade_kernels.batch_buffers", "shading.shade_kernels.surface_point"):
        assert any(n.endswith(leaf) for n in names), (leaf, sorted(names))
    for key, wide in report.items():
        if key.startswith("rasterizer.shading.shade_kernels.surface_point"):
            assert {w.split(":")[0].removeprefix("arg.") for w in wide} <= {"w0", "w1", "w2"}, (key, wide)
        elif key.startswith("rasterizer.shading.shade_kernels.light_batch"):
            # Its output is the caller's float64 image (or vertex colours).
            assert {w.split(":")[0].removeprefix("arg.") for w in wide} <= {"out"}, (key, wide)
        else:
            assert wide == [], (key, wide)


def test_a_constant_float32_cannot_hold_is_an_error():
    assert to_float32(0.1, "x") == np.float32(0.1)
    for value in (1e-300, 5e-324, 1e300):
        with pytest.raises(ValueError, match="FLOAT32_VALUES"):
            to_float32(value, "somewhere")
    with pytest.raises(ValueError, match="literal"):
        _float32_code((lambda d: d / max(d, 1e-300)).__code__, "a floor")


def test_float64_precision_is_the_function_itself():
    from rasterizer.shading import shade_kernels as k

    assert for_precision(k.resolve_shade_phong, "float64") is k.resolve_shade_phong
    assert float32_twin(k.resolve_shade_phong) is not k.resolve_shade_phong
    assert float32_twin(k.next_run) is k.next_run  # no lighting in it: not twinned
    with pytest.raises(ValueError):
        for_precision(k.resolve_shade_phong, "float16")


# -- degenerate inputs stay finite in float32 ---------------------------------

unit32 = python_function(float32_twin(md.unit))
unit32_numba = float32_twin(md.unit)
lobe32 = python_function(float32_twin(md.lobe_power))
ggx32 = python_function(float32_twin(md.ggx_smith_lobe))
beckmann32 = python_function(float32_twin(md.beckmann_smith_lobe))

float32_values = st.floats(width=32, allow_nan=False, allow_infinity=False)


@given(float32_values, float32_values, float32_values)
def test_float32_unit_is_finite_and_unit_length_or_zero(x, y, z):
    """Tiny (the squares underflow), huge (they overflow) and zero vectors:
    the float32 ranges of `models.FLOAT32_VALUES` keep `unit` finite, of
    length 1 within float32 rounding, and zero for the zero vector, in
    both backends (the same bits)."""
    v = np.array([x, y, z], dtype=np.float32)
    ux, uy, uz, length = unit32(v[0:1], v[1:2], v[2:3])
    u = np.array([ux[0], uy[0], uz[0]])
    assert u.dtype == np.float32 and np.isfinite(u).all()
    if (v == 0).all():
        assert (u == 0).all() and length[0] == 0
    else:
        assert abs(float(np.linalg.norm(u.astype(np.float64))) - 1.0) <= 4 * EPS32
        assert np.sign(u).tolist() == np.sign(v).tolist() or (np.abs(u) < 1e-6).any()
    scalar = unit32_numba(v[0], v[1], v[2])
    assert [np.float32(c) for c in scalar[:3]] == u.tolist()


@given(st.floats(0, 1, width=32), st.integers(0, 1024) | st.floats(0, 5000, width=32))
def test_float32_lobe_power_is_in_the_unit_interval(x, n):
    """Within about n ulps of x^n; whole exponents flush what would fall
    below LOBE_FLOOR (2^-62) to 0, so no subnormal float32 is ever formed
    (they cost ~100x on x86); pow (other exponents) is not flushed."""
    r = lobe32(np.array([x], dtype=np.float32), np.float32(n))
    assert r.dtype == np.float32 and 0.0 <= r[0] <= 1.0
    floor = float(md.FLOAT32_VALUES["LOBE_FLOOR"])
    exact = float(x) ** float(n) if float(n) > 0 or float(x) > 0 else 1.0
    assert abs(float(r[0]) - exact) <= 2 * EPS32 * (float(n) + 2) * max(exact, 1e-38) + floor + 1e-37
    if float(n) == int(n) and float(n) <= md.SQUARING_MAX_EXPONENT:
        assert r[0] == 0 or r[0] >= floor


cosines = st.floats(-1, 1, width=32)


@given(cosines, cosines, cosines, st.floats(0, 1, width=32))
def test_float32_microfacet_lobes_are_finite_and_non_negative(nl, nv, nh, alpha):
    """Grazing angles, N.V = 0 and alpha -> 0 (floored at ALPHA_MIN): the
    float32 division floor (the smallest normal float32) keeps them finite."""
    args = [np.array([c], dtype=np.float32) for c in (nl, nv, nh)] + [np.float32(alpha)]
    for lobe in (ggx32, beckmann32):
        r = lobe(*args)
        assert r.dtype == np.float32 and np.isfinite(r).all() and (r >= 0).all()
