"""`shading.lighting_kernels.light_points` (the vectorized passes the fused Phong
kernel lights with) against `illuminate` point by point: the same bits, in
float64 and in float32 (their `shading.float32` twins), on random batches
of every reflection model, light kind, fog mode and viewer, every kernel
variant bit, with zero, tiny and huge normals and mixed batch lengths."""

import numba
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rasterizer.shading.float32 import float32_twin
from rasterizer.shading.bundles import Lighting, no_shadows
from rasterizer.shading.lighting_kernels import B_B, B_G, B_NX, B_PX, B_R, BATCH_ROWS, CHUNK, N_SCRATCH, light_points
from rasterizer.scene.schema import Fog, Light, Material, RenderSettings
from rasterizer.shading import variants as vr
from rasterizer.shading.illumination import illuminate
from rasterizer.shading.tables import environment_table, light_table, material_table


def _scalar_loop(lit):
    @numba.njit(cache=False)
    def loop(n, px, py, pz, nx, ny, nz, mats, m, lights, ga, env, variant, r, g, b):
        for k in range(n):
            r[k], g[k], b[k] = lit(px[k], py[k], pz[k], nx[k], ny[k], nz[k], mats, m, lights, ga[0], ga[1], ga[2], env,
                                   variant)
    return loop


PATHS = {
    np.float64: (light_points, _scalar_loop(illuminate)),
    np.float32: (float32_twin(light_points), _scalar_loop(float32_twin(illuminate))),
}

colours = st.tuples(*[st.floats(0, 1)] * 3)
materials = st.builds(
    lambda model, ka, kd, ks, e, shin, weight, dist, rough: Material(
        name="m", model=model, ambient=ka, diffuse=kd, specular=ks, emission=e, shininess=shin,
        specular_weight=weight if model in ("phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized")
        else "constant", distribution=dist, roughness=rough if model == "cook-torrance" else None),
    st.sampled_from(["unlit", "lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized",
                     "cook-torrance"]),
    colours, colours, colours, colours,
    st.sampled_from([0.0, 1.0, 7.0, 48.0, 13.5, 300.0, 1024.0, 2000.0]),
    st.sampled_from(["constant", "fresnel"]), st.sampled_from(["ggx", "beckmann"]),
    st.floats(0.01, 1.0),
)
positions = st.tuples(*[st.floats(-5, 5)] * 3)
directions = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda d: sum(c * c for c in d) > 1e-3).map(
    lambda d: tuple(c / sum(x * x for x in d) ** 0.5 for c in d))
lights = st.one_of(
    st.builds(lambda p, a: Light(type="point", position=p, attenuation=a), positions,
              st.tuples(st.floats(0.5, 2), st.floats(0, 1), st.floats(0, 1))),
    st.builds(lambda d: Light(type="directional", direction=d), directions),
    st.builds(lambda p, d, cut, ex, inner: Light(type="spot", position=p, direction=d, cutoff=cut, exponent=ex,
                                                 inner_cutoff=min(inner, cut)),
              positions, directions, st.floats(5, 90), st.floats(0, 64), st.floats(0, 90)),
)
environments = st.sampled_from([
    environment_table(),
    environment_table(RenderSettings(viewer="infinite")),
    environment_table(RenderSettings(), Fog(mode="exp2", density=0.2, color=(0.5, 0.6, 0.7))),
    environment_table(RenderSettings(), Fog(mode="linear", front=1.0, back=9.0, apply="cue")),
    environment_table(RenderSettings(), Fog(mode="exp", density=0.3, apply="blend")),
])
special_normals = st.sampled_from([(0.0, 0.0, 0.0), (0.0, 0.0, 1e-30), (1e30, -1e30, 0.0), (0.0, 2.0**-70, 0.0)])


@settings(max_examples=60, deadline=None)
@given(st.lists(materials, min_size=1, max_size=3), st.lists(lights, min_size=0, max_size=3), environments,
       st.integers(0, vr.ALL), st.integers(1, CHUNK), st.integers(0, 2**31 - 1), special_normals,
       st.sampled_from([np.float64, np.float32]))
def test_batch_lighting_is_illuminate_point_by_point(mats, lts, env, variant, n, seed, special, dtype):
    batch, scalar = PATHS[dtype]
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(3, n)) * 2.0
    p[2] -= 4.0
    nrm = rng.normal(size=(3, n))
    nrm[:, rng.random(n) < 0.1] = np.array(special)[:, None]  # some degenerate or extreme normals
    table = material_table(mats).astype(dtype)
    light_rows = light_table(tuple(lts), np.eye(4)).astype(dtype)
    if len(lts) == 0:
        light_rows = np.zeros((0, light_table((Light(type="point", position=(0.0, 0.0, 0.0)),), np.eye(4)).shape[1]),
                              dtype)
    ga = np.array([0.1, 0.2, 0.3], dtype)
    args = [np.ascontiguousarray(a, dtype=dtype) for a in (*p, *nrm)]
    e = env.astype(dtype)
    for m in range(len(mats)):
        points = np.full((BATCH_ROWS, CHUNK), np.nan, dtype)
        for row, values in enumerate(args):
            points[B_PX + row, :n] = values
        want = [np.full(n, np.nan, dtype) for _ in range(3)]
        batch(n, points, m, Lighting(table, light_rows, ga, e, *no_shadows(dtype)), variant, np.zeros((N_SCRATCH, CHUNK), dtype))
        scalar(n, *args, table, m, light_rows, ga, e, variant, *want)
        np.testing.assert_array_equal(points[B_PX:B_NX + 3, :n], np.array(args))  # positions and normals are read only
        got = [points[B_R, :n], points[B_G, :n], points[B_B, :n]]
        for a, b in zip(got, want):
            assert np.isfinite(a).all()  # written, and finite for finite points
            np.testing.assert_array_equal(a, b)
