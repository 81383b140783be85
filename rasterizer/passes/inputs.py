"""The shading stage's inputs, built in one place from the scene, its packed
arrays, the camera and the plan: view-space geometry in the shading
precision and the plan's material and light tables."""

from __future__ import annotations

import dataclasses

import numpy as np

from rasterizer.frontend.view_space import view_space
from rasterizer.scene.schema import Scene
from rasterizer.shading.shade import ShadingInputs
from rasterizer.shading.tables import back_material_rows, environment_table, light_table, material_table
from rasterizer.shading.variants import SURFACE_MAPS, TEXTURE, VERTEX_COLOR


def shading_inputs(scene: Scene, packed, view: np.ndarray, render_plan) -> ShadingInputs:
    """View-space geometry and the plan's tables, as the shading stage needs them."""
    settings = scene.render
    face_back, triangle_back, vertex_back = back_material_rows(scene, packed)  # two-sided lighting
    # Face centroids and plane normals are lit only by flat shading.
    face_rows = slice(None) if settings.shading == "flat" else slice(0, 0)
    dtype = np.float32 if settings.shading_precision == "float32" else np.float64
    positions, normals = view_space(view, packed.positions, packed.normals, dtype, settings.backend)
    centroids, face_normals = view_space(view, packed.face_centroids[face_rows], packed.face_normals[face_rows], dtype,
                                         settings.backend)
    # Vertex colours (kd factors, `pack`): read by the lighting only with the VERTEX_COLOR bit.
    colored = packed.vertex_colors is not None
    vertex_colors = np.ascontiguousarray(packed.vertex_colors, dtype=dtype) if colored else None
    face_colors = np.ascontiguousarray(packed.face_colors[face_rows], dtype=dtype) if colored else None
    inputs = ShadingInputs(
        triangles=packed.triangles,
        triangle_face=packed.triangle_face,
        triangle_material=packed.triangle_material,
        positions=positions,
        normals=normals,
        vertex_material=packed.vertex_material,
        face_centroids=centroids,
        face_normals=face_normals,
        face_material=packed.face_material,
        materials=material_table(planned_materials(packed.materials, render_plan)),
        lights=light_table(tuple(scene.lights[i] for i in render_plan.kept_lights), view),
        global_ambient=np.asarray(scene.ambient, dtype=np.float64),
        background=np.asarray(settings.background, dtype=np.float64),
        environment=environment_table(settings, scene.fog),
        triangle_back_material=triangle_back,
        face_back_material=face_back,
        vertex_back_material=vertex_back,
        variant=render_plan.variant | (VERTEX_COLOR if colored else 0) | (TEXTURE if packed.textured else 0),
        vertex_colors=vertex_colors,
        face_colors=face_colors,
        textures=frame_textures(scene, packed, view) if packed.textured or surface_mapped(render_plan) else None,
    )
    if settings.shading_precision != "float64":
        inputs = inputs.in_precision(settings.shading_precision)
    return inputs


def frame_textures(scene: Scene, packed, view: np.ndarray):
    """The `Textures` bundle of a frame (`shading.texture_sample`): the packed
    texture coordinates, each triangle's screen-space plane equations of them
    through the scene's camera at the sample raster, and the material rows'
    maps with their mip pyramids."""
    from rasterizer.geometry.transforms import apply_points, clip_from_view
    from rasterizer.shading.bundles import Textures
    from rasterizer.shading.texture_sample import texture_tables, uv_frames

    settings = scene.render
    uv = packed.vertex_uvs if packed.vertex_uvs is not None else np.zeros((len(packed.positions), 2))
    projection = clip_from_view(scene.camera, settings.width / settings.height)
    frames = uv_frames(apply_points(view, packed.positions), packed.triangles, uv, projection,
                       settings.width * settings.samples, settings.height * settings.samples)
    tables = texture_tables(packed.materials)
    return Textures(np.ascontiguousarray(uv, dtype=np.float64), frames, *tables,
                    view_tangents(packed, uv, view, tables[5]))


def surface_mapped(render_plan) -> bool:
    """Whether the plan keeps a material with a specular, shininess, ambient or normal map."""
    return bool(render_plan.variant & SURFACE_MAPS)


def view_tangents(packed, uv: np.ndarray, view: np.ndarray, surface_maps: np.ndarray) -> np.ndarray:
    """The packed vertices' tangent frames (`geometry.tangents`) in view
    space, (V, 4) float64; (0, 4) when no material has a normal map."""
    from rasterizer.shading.bundles import S_NORMAL

    if not (surface_maps[:, S_NORMAL] >= 0).any():
        return np.zeros((0, 4))
    from rasterizer.geometry.tangents import vertex_tangents
    from rasterizer.geometry.transforms import apply_directions

    world = vertex_tangents(packed.positions, packed.triangles, uv, packed.normals)
    out = np.empty_like(world)
    # A tangent is a direction along the surface: it moves with the view's rotation.
    out[:, :3] = apply_directions(view[:3, :3], world[:, :3])
    out[:, 3] = world[:, 3]
    return np.ascontiguousarray(out)


def planned_materials(materials, render_plan):
    """Materials as the kernels should see them: a specular term the plan
    dropped is skipped by running the Lambert model, which adds the
    same exact zero the dropped term would have."""
    out = []
    for m in materials:
        terms = render_plan.material_terms(m.name)
        # (A Fresnel-weighted W(theta) is not zero where ks is: it reaches 1 at grazing.)
        if m.model in ("phong", "blinn-phong") and "specular" not in terms and m.specular_weight == "constant":
            m = dataclasses.replace(m, model="lambert")
        out.append(m)
    return out


def frame_shading_inputs(frame) -> ShadingInputs:
    """`shading_inputs` of a frame whose pack, camera and plan are done
    (with its shadow maps, when the shadow passes made any)."""
    from rasterizer.passes.light_depth_pass import with_shadows

    inputs = with_shadows(shading_inputs(frame.scene, frame.packed, frame.matrices.view_from_world, frame.plan), frame)
    if inputs.textures is not None:
        frame.allocated["textures"] = int(sum(a.nbytes for a in inputs.textures))
    return inputs


def frame_terms(frame, frags) -> None:
    """The lighting-term AOVs the frame asks for (`shading.terms`), of the
    resolved `frags` its colour was shaded from, into `frame.terms`."""
    from rasterizer.shading.aov import term_names

    names = term_names(frame.aovs)
    if names:
        from rasterizer.shading.terms import fragment_terms, light_rows

        frame.terms = fragment_terms(frags, frame.inputs, frame.settings.shading, names,
                                     light_rows(frame.plan.kept_lights))
