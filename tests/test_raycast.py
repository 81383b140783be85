"""Ray casting, the analytic ground truth, against closed forms and the rasterizer."""

import numpy as np
import pytest

import rasterizer as rz

ORTHO = {"projection": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": 4, "near": 1, "far": 20}


def scene(objects, camera=ORTHO, w=64, h=64, **render):
    return rz.scene_from_dict({
        "render": {"width": w, "height": h, "background": [0, 0, 0], **render},
        "camera": camera,
        "ambient": {"color": [0, 0, 0]},
        "lights": [{"type": "directional", "direction": [0, 0, -1]}],
        "materials": {"m": {"model": "lambert", "diffuse": [1, 1, 1], "ambient": [0, 0, 0]}},
        "objects": objects,
    })


def test_sphere_silhouette_and_lambert_are_exact():
    """Orthographic view of a unit sphere lit along the view axis: a pixel at
    distance rho from the centre shows sqrt(1 - rho^2) exactly."""
    r = rz.render(scene([{"mesh": "sphere", "material": "m"}]), visibility="raycast")
    xs = (np.arange(64) + 0.5) / 64 * 4 - 2
    x, y = np.meshgrid(xs, -xs)
    rho2 = x * x + y * y
    inside = rho2 < 1
    np.testing.assert_array_equal(r.face >= 0, inside)
    np.testing.assert_allclose(r.rgb[..., 0][inside], np.sqrt(1 - rho2[inside]), rtol=0, atol=1e-12)


def test_plane_depth_matches_the_rasterizer_exactly_where_both_draw():
    """A plane is exact as two triangles, so ray-cast and rasterized depths agree."""
    cam = {"position": [0, 3, 6], "look_at": [0, 0, 0], "fov": 50, "near": 0.5, "far": 50}
    s = scene([{"mesh": "plane", "size": 4, "material": "m"}], camera=cam)
    a, b = rz.render(s, visibility="raycast"), rz.render(s, visibility="zbuffer")
    both = (a.face >= 0) & (b.face >= 0)
    assert both.mean() > 0.15
    # Rasterized depth interpolates the corners snapped to 1/256 pixel, so it
    # may differ from the exact plane by the depth change over that snap.
    grad = max(np.abs(np.diff(a.depth, axis=0)[np.isfinite(np.diff(a.depth, axis=0))]).max(),
               np.abs(np.diff(a.depth, axis=1)[np.isfinite(np.diff(a.depth, axis=1))]).max())
    np.testing.assert_allclose(a.depth[both], b.depth[both], rtol=0, atol=2 * grad / 256)
    np.testing.assert_allclose(a.rgb[both], b.rgb[both], rtol=0, atol=1e-9)
    # Coverage differs at most on the plane's outline (snapping of its corners).
    assert ((a.face >= 0) != (b.face >= 0)).sum() <= 4 * 64


def test_tessellated_sphere_converges_to_the_ray_cast():
    cam = {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 45}
    errors = []
    for level in (1, 3, 5):
        s = scene([{"mesh": "sphere", "subdivisions": level, "material": "m"}], camera=cam, w=48, h=48)
        truth = rz.render(s, visibility="raycast").rgb
        errors.append(np.sqrt(np.mean((rz.render(s, shading="phong").rgb - truth) ** 2)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.02


@pytest.mark.parametrize("kind", ["cube", "uv-sphere"])
def test_transformed_shapes_hit_where_the_rasterizer_draws(kind):
    cam = {"position": [2, 2, 5], "look_at": [0, 0, 0], "fov": 45}
    obj = {"mesh": kind, "material": "m", "transform": {"rotate": [20, 35, 10], "scale": [1.2, 0.7, 1.0], "translate": [0.2, 0, 0]}}
    if kind == "uv-sphere":
        obj.update({"segments": 96, "rings": 48})
    s = scene([obj], camera=cam)
    a, b = rz.render(s, visibility="raycast"), rz.render(s)
    differ = (a.face >= 0) != (b.face >= 0)
    assert differ.mean() < 0.01  # only silhouette pixels
    both = (a.face >= 0) & (b.face >= 0)
    assert np.abs(a.rgb[both] - b.rgb[both]).mean() < 0.01


def test_supersampled_ray_cast_averages_samples():
    s = scene([{"mesh": "sphere", "material": "m"}], w=16, h=16)
    one = rz.render(s, visibility="raycast", samples=1).rgb
    four = rz.render(s, visibility="raycast", samples=4).rgb
    assert four.shape == one.shape
    edge = (one[..., 0] == 0) & (four[..., 0] > 0)  # pixels the outline only partly covers
    assert edge.any()


def test_the_normal_aov_is_the_exact_surface_normal_and_agrees_with_the_rasterizer():
    """Orthographic view of the unit sphere: the view-space normal at pixel
    (x, y) is (x, y, sqrt(1 - x^2 - y^2)); the tessellated z-buffer's normal
    AOV lies within a few degrees of it."""
    s = scene([{"mesh": "sphere", "subdivisions": 5}])
    ray = rz.render(s, visibility="raycast", aovs=("normal",))
    ras = rz.render(s, visibility="zbuffer", aovs=("normal",))
    hit = ray.face >= 0
    assert hit.sum() > 700  # pi / 16 of the 64 x 64 pixels
    np.testing.assert_array_equal(ray.normal[~hit], 0.0)
    np.testing.assert_allclose(np.linalg.norm(ray.normal[hit], axis=1), 1.0, atol=1e-12)
    both = hit & (ras.face >= 0)
    cos = np.einsum("ij,ij->i", ray.normal[both], ras.normal[both])
    assert np.all(cos > np.cos(np.radians(3.0)))
