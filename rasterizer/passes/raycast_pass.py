"""The ray-cast pass: the analytic ground truth (seed 003's ray casting).

One ray per sample, intersected with the exact shapes the primitives
approximate (`visibility.raycast`), lit with the same lighting equation
(`shading.shade.shade_points`, NumPy). Opaque surfaces only; faces are
reported per object, and the normal AOV is the exact surface normal. It needs no screen triangles, so the front end does
not run for it. Diffuse maps multiply kd at each hit's texture coordinates
(`hit_colors`, level 0 of the map: nearest, or bilinear for the bilinear and
trilinear filters, since a ray has no footprint here); opacity maps cut hits
out in `visibility.raycast` itself. The surface maps (specular, shininess,
ambient, normal) are read the same way and applied as Phong shading applies
them (`hit_surface`, with each mesh hit's tangent frame from the ray cast).
Vertex colours are not applied (`plan` warns)."""

from __future__ import annotations

import numpy as np

from rasterizer.passes.base import VisibilityPass
from rasterizer.passes.inputs import frame_shading_inputs


class RaycastPass(VisibilityPass):
    name = "raycast"
    needs = ("packed", "plan", "matrices")
    needs_screen = False

    def find_visible(self, frame) -> None:
        from rasterizer.visibility.raycast import raycast

        from rasterizer.passes.inputs import surface_mapped

        settings = frame.settings
        frame.visible = raycast(frame.scene, frame.matrices.view_from_world, settings.width, settings.height,
                                settings.samples, tangents=surface_mapped(frame.plan))

    def shade(self, frame) -> None:
        from rasterizer.pack import material_rows
        from rasterizer.shading.shade import shade_points

        scene, hits = frame.scene, frame.visible
        frame.inputs = inputs = frame_shading_inputs(frame)
        rows = np.array([material_rows(scene).get(o.material, 0) for o in scene.objects] or [0], dtype=np.int64)
        hit = hits.obj >= 0
        rgb = np.empty((len(hits.obj), 3))
        rgb[:] = inputs.background
        # One shadow ray per hit point and casting light, for the colour and the terms alike.
        shadow = _shadow_rays(frame, hits.p_view[hit]) if hit.any() else None
        colors = hit_colors(inputs, rows[hits.obj[hit]], hits.uv[hit]) if hit.any() else None
        normals, surface = hits.n_view[hit], None
        if hit.any() and inputs.surface_mapped:
            surface, normals = hit_surface(inputs, rows[hits.obj[hit]], hits.uv[hit], hits.tangent[hit], normals)
        if hit.any():
            rgb[hit] = shade_points(
                np.ascontiguousarray(hits.p_view[hit]), np.ascontiguousarray(normals),
                np.ascontiguousarray(rows[hits.obj[hit]]), inputs, "numpy", shadow=shadow, colors=colors,
                surface=surface,
            )
        frame.rgb = rgb
        from rasterizer.shading.aov import term_names

        names = term_names(frame.aovs)
        if names:
            from rasterizer.shading.terms import light_rows, point_terms

            # The terms at the same hit points, lit the same way; the background where nothing is hit.
            point_names = [n for n in names if n != "background"]
            values = point_terms(hits.p_view[hit], normals, rows[hits.obj[hit]], inputs, point_names,
                                 light_rows(frame.plan.kept_lights), colors=colors, shadow=shadow, surface=surface)
            for name in names:
                image = np.zeros((len(hits.obj), 3))
                if name == "background":
                    image[~hit] = inputs.background
                else:
                    image[hit] = values[name]
                frame.terms[name] = image

    def resolve(self, frame) -> None:
        from rasterizer.visibility.raycast import window_depth

        scene, hits, settings = frame.scene, frame.visible, frame.settings
        s = settings.samples
        hit = hits.obj >= 0
        h, w = settings.height * s, settings.width * s
        frame.rgb = frame.rgb.reshape(h, w, 3)
        frame.terms = {name: image.reshape(h, w, 3) for name, image in frame.terms.items()}
        frame.depth = np.where(hit, window_depth(hits.z_view, scene), np.inf).reshape(h, w)
        first_face = np.r_[0, np.cumsum(np.bincount(frame.packed.face_object, minlength=len(scene.objects)))]
        frame.face = np.where(hit, first_face[np.maximum(hits.obj, 0)], -1).reshape(h, w)
        if "normal" in frame.aovs:
            # The exact surface normal of the hit (view space, unit), zero where nothing is hit.
            frame.normal = np.where(hit[:, None], hits.n_view, 0.0).reshape(h, w, 3)

    def summary(self, frame) -> dict:
        settings, hits = frame.settings, frame.visible
        return {"visibility": "raycast", "rays": int(len(hits.obj)), "points_lit": int((hits.obj >= 0).sum()),
                "pixels": settings.width * settings.height, "samples_per_pixel": settings.samples ** 2}


def hit_colors(inputs, material: np.ndarray, uv: np.ndarray) -> np.ndarray | None:
    """The kd factors (N, 3) of N hits of material rows `material` at texture
    coordinates `uv`: each diffuse map's colour there (`texture_sample.sample`
    with no footprint: level 0), 1 for materials without one; None when the
    shading reads no colour factors (no diffuse map is kept)."""
    if not inputs.textured:
        return None
    from rasterizer.jit import python_function
    from rasterizer.shading.texture_sample import sample

    maps = inputs.textures
    out = np.ones((len(material), 3))
    tex = maps.map_of_material[material]
    read = python_function(sample)
    for k in np.unique(tex[tex >= 0]):
        sel = tex == k
        zero = np.zeros(int(sel.sum()))
        out[sel] = np.stack(read(maps, int(k), uv[sel, 0], uv[sel, 1], zero, zero, zero, zero), axis=1)
    return out


def hit_surface(inputs, material: np.ndarray, uv: np.ndarray, tangent: np.ndarray,
                normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The surface maps at N hits of material rows `material`: their (N, 7)
    factors of ka, ks and the shininess (`surface_maps.surface_factors`) and
    their view-space normals bent by the normal maps (`surface_maps.bent_normal`
    with each hit's own tangent frame, `tangent` (N, 4)), each map read at the
    hit's texture coordinates with no footprint (level 0), as `hit_colors`
    reads the diffuse maps; the NumPy path of `surface_maps.modulate_surface`."""
    from rasterizer.jit import python_function
    from rasterizer.shading import surface_maps as sm
    from rasterizer.shading.bundles import S_NORMAL

    maps = inputs.textures
    factors = np.ones((len(material), 7))
    out = np.array(normals, dtype=np.float64)
    surface_factors = python_function(sm.surface_factors)
    bent_normal = python_function(sm.bent_normal)
    for m in np.unique(material):
        sel = material == m
        count = int(sel.sum())
        zero = np.zeros(count)
        at = (uv[sel, 0], uv[sel, 1], zero, zero, zero, zero)
        factors[sel] = np.stack(np.broadcast_arrays(*surface_factors(int(m), maps, at)), axis=1)
        if maps.surface_maps[m, S_NORMAL] >= 0:
            # Each hit's tangent is its own "vertex": barycentrics (1, 0, 0) read it unchanged.
            own = np.arange(count)
            v = out[sel]
            bent = bent_normal(np.ones(count), zero, zero, own, own, own, int(m), maps._replace(tangent=tangent[sel]),
                               at, v[:, 0], v[:, 1], v[:, 2])
            out[sel] = np.stack(bent, axis=1)
    return factors, out


def _shadow_rays(frame, p_view):
    """(kept lights, N) shares of each light reaching each hit point: a
    shadow ray per point for every light the plan says casts shadows
    (`visibility.raycast.light_reaches`), 1 for the others; None when none does."""
    if not frame.plan.shadows:
        return None
    from rasterizer.visibility.raycast import light_reaches

    kept = list(frame.plan.kept_lights)
    shadow = np.ones((len(kept), len(p_view)))
    for sp in frame.plan.shadows:
        shadow[kept.index(sp.light)] = light_reaches(frame.scene, frame.matrices.view_from_world, p_view,
                                                     frame.scene.lights[sp.light])
    return shadow
