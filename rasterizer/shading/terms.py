"""The lighting-term AOVs: the linear image split into the terms of the lighting equation.

`shading.illumination`'s equation (seed 004_e399e93550d2857a.txt's Phong reflection model with
its illumination matrix, seed 003_86b2427b9f1716a8.txt's attenuation, spot
factor and depth cueing, seed 000_6513f72eb49251f1.txt's fog and depth cue):

  I = emission + ka Ia_global
      + sum_i att_i spot_i (ka Ia_i + cue (kd Id_i max(N.L, 0) + W Is_i spec_i))

is a sum, and each AOV is one of its terms at every pixel (`shading.aov.TERM_NAMES`):

  emission    the material's emission colour;
  ambient     ka Ia_global + sum_i att_i spot_i ka Ia_i;
  diffuse     sum_i att_i spot_i cue kd Id_i max(N.L, 0) (the normalized
              models' and Cook-Torrance's diffuse part), and an unlit
              material's colour;
  specular    sum_i att_i spot_i cue W Is_i spec_i (Cook-Torrance: its lobe
              with Fresnel);
  fog         (1 - f) fog_color where `[fog] apply = "blend"` (else 0);
  background  the background colour's share of each pixel (1 where nothing
              is covered; what shows through translucent surfaces).

How fog enters: with `apply = "blend"` the final colour is
f I + (1 - f) fog_color, so every lit term above is multiplied by the same
f (emission and ambient included) and the fog colour's share is its own
`fog` term; with `apply = "cue"` the diffuse and specular terms carry the
cue factor f already (seed 000's depth cueing) and `fog` is 0. So

  emission + ambient + diffuse + specular + fog + background = Result.rgb

before clamping, exposure and tone mapping, in every shading mode and
visibility path, to rounding (the terms are summed in another order than
the kernels sum them). Per light ("diffuse@2", `shading.aov.LIGHT_TERM_NAMES`):
the ambient, diffuse and specular parts of light 2 alone (its index in
the scene's [[lights]]); the sum over lights of diffuse@i is diffuse less
any unlit colour, of ambient@i is ambient less ka Ia_global. A light the
render plan dropped (it reaches nothing) has zero terms.

How they are computed: each term is `illumination.illuminate` itself with
the other terms switched off, on the NumPy path (plain Python on arrays,
`jit.python_function`, in the render's shading precision): the variant bits
of the other terms cleared (emission, ambient, specular), kd set to 0 where
the diffuse term must vanish, one light's row of the light table for a
per-light term, the global ambient 0 for a per-light ambient term, and the
fog colour 0 so the fog blend scales by f and adds nothing. Every term is
the one formulation of the lighting, evaluated at the same points the
colour was (per pixel for Phong shading, per vertex then interpolated for
Gouraud, per face for flat shading), then composited and filtered as the
colour is: the A-buffer's over operator with the colour's weights
(`transparency.shade_lists`), the supersampling filter
(`passes.prepare.downsample`). A render without these AOVs never runs this
module.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import python_function
from rasterizer.shading import tables as tb
from rasterizer.shading.models import UNLIT
from rasterizer.shading import variants as vr
from rasterizer.shading.aov import split_term
from rasterizer.shading.float32 import for_precision
from rasterizer.shading.illumination import facing, illuminate
from rasterizer.visibility.edges import mix3

_mix3 = python_function(mix3)
#: The terms a shaded point has (the background is not a point's: `fragment_terms`).
POINT_TERMS = ("emission", "ambient", "diffuse", "specular", "fog")
_SWITCHED = vr.EMISSION | vr.AMBIENT | vr.SPECULAR
#: Points lit at once: the NumPy temporaries of one chunk are a few MiB.
CHUNK_POINTS = 1 << 16


def light_rows(kept_lights) -> dict[int, int]:
    """Scene light index -> row of the shading light table (the plan's kept lights, in order)."""
    return {int(index): row for row, index in enumerate(kept_lights)}


def _switched_off(inputs, term: str, light: int | None, rows: dict[int, int]):
    """(materials, lights, global ambient, environment, variant) with which
    `illuminate` gives only `term` (of scene light `light`, or of all)."""
    mats = np.array(inputs.materials, copy=True)
    env = np.array(inputs.env(), copy=True)
    ga = np.array(inputs.ambient(), copy=True)
    lights = inputs.lights
    variant = inputs.variant
    # The fog blend f c + (1 - f) fog_color with a black fog colour is f c:
    # every term is scaled by f, and the fog colour's share is the fog term.
    if term != "fog":
        env[tb.E_FOG_COLOR:tb.E_FOG_COLOR + 3] = 0.0
    if term in ("emission", "fog"):
        # No lights loop; kd 0 so an unlit material adds nothing but its emission.
        mats[:, tb.M_DIFFUSE:tb.M_DIFFUSE + 3] = 0.0
        variant = variant & (vr.EMISSION | vr.FOG) if term == "emission" else variant & vr.FOG
    else:
        variant = variant & ~_SWITCHED
        if term == "ambient":
            variant |= inputs.variant & vr.AMBIENT
        elif term == "specular":
            variant |= inputs.variant & vr.SPECULAR
        if term != "diffuse":
            mats[:, tb.M_DIFFUSE:tb.M_DIFFUSE + 3] = 0.0
    # Vertex colours are factors of the table's kd (`pack`): zeroed with it
    # above, read as the render read them where kd stays; so are the surface
    # maps' factors of ka, ks and the shininess (`shading.surface_maps`).
    variant |= inputs.variant & (vr.VERTEX_COLOR | vr.SURFACE_MAPS)
    if light is not None:
        # An unlit colour is no light's: zero for every light's term.
        mats[mats[:, tb.M_MODEL] == UNLIT, tb.M_DIFFUSE:tb.M_DIFFUSE + 3] = 0.0
        ga[:] = 0.0  # the global ambient is no light's either
        row = rows.get(light)
        lights = lights[row:row + 1] if row is not None else lights[0:0]
    return mats, np.ascontiguousarray(lights), ga, env, variant


def point_terms(p: np.ndarray, n: np.ndarray, material: np.ndarray, inputs, names, rows: dict[int, int],
                colors: np.ndarray | None = None, shadow: np.ndarray | None = None,
                surface: np.ndarray | None = None) -> dict:
    """{name: (N, 3) float64} of the point terms `names` (not "background")
    at N view-space points with normals `n` (as `illuminate` takes them) and
    material rows `material`, lit in `inputs.precision`, CHUNK_POINTS at a
    time (the NumPy temporaries of `illuminate` stay a few MiB). `colors`:
    the points' kd factors (N, 3) (vertex colours), or None. `shadow`: per
    light the share of it reaching each point (L, N), given by the caller
    (the ray cast's shadow rays); None: from the inputs' shadow maps.
    `surface`: the points' (N, 7) factors of ka, ks and the shininess
    (`shade.surface_inputs`, Phong shading's surface maps), or None."""
    p = np.ascontiguousarray(p, dtype=inputs.dtype)
    n = np.ascontiguousarray(n, dtype=inputs.dtype)
    material = np.asarray(material, dtype=np.int64)
    if colors is not None and not (inputs.variant & vr.VERTEX_COLOR):
        colors = None
    colors = None if colors is None else np.ascontiguousarray(colors, dtype=inputs.dtype)
    out = {name: np.zeros((len(p), 3), dtype=np.float64) for name in names}
    switched = {name: _switched_off(inputs, *split_term(name), rows) for name in names}
    for start in range(0, len(p), CHUNK_POINTS):
        part = slice(start, start + CHUNK_POINTS)
        values = _chunk_terms(p[part], n[part], material[part], inputs, names, rows, switched,
                              None if colors is None else colors[part],
                              None if shadow is None else np.ascontiguousarray(shadow[:, part], dtype=inputs.dtype),
                              None if surface is None else surface[part])
        for name in names:
            out[name][part] = values[name]
    return out


def _chunk_terms(p, n, material, inputs, names, rows, switched, colors=None, shadow=None, surface=None) -> dict:
    body = python_function(for_precision(illuminate, inputs.precision))
    groups = [(int(m), material == m) for m in np.unique(material)]
    # Per light the share of it that reaches each point, where lights cast
    # shadows (`ShadingInputs.shadow_factors`, (L, N)); None: nothing is shadowed.
    if shadow is None:
        shadow_factors = getattr(inputs, "shadow_factors", None)
        shadow = shadow_factors(p, n) if shadow_factors is not None and len(p) else None
    out = {}
    for name in names:
        light = split_term(name)[1]
        mats, lights, ga, env, variant = switched[name]
        light_shadow = shadow
        if shadow is not None and light is not None:
            row = rows.get(light)
            light_shadow = shadow[row:row + 1] if row is not None else shadow[0:0]
        rgb = np.zeros((len(p), 3), dtype=np.float64)
        for m, sel in groups:
            q, v = p[sel], n[sel]
            args = (q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], mats, m, lights, *ga, env, variant)
            color = None if colors is None else (colors[sel, 0], colors[sel, 1], colors[sel, 2])
            factors = None if surface is None else tuple(surface[sel, c] for c in range(7))
            if light_shadow is None:
                r, g, b = body(*args, color=color, surface=factors)
            else:
                r, g, b = body(*args, shadow=light_shadow[:, sel], color=color, surface=factors)
            rgb[sel, 0], rgb[sel, 1], rgb[sel, 2] = r, g, b
        out[name] = rgb
    return out


def fragment_terms(frags, inputs, mode: str, names, rows: dict[int, int]) -> dict:
    """{name: (H, W, 3) float64} of the term AOVs `names` for resolved
    `Fragments`, shaded as `shade.shade` shades them in `mode`: per pixel
    (Phong), per vertex and interpolated (Gouraud), per face (flat), the
    back lighting where a two-sided triangle shows its back; "background"
    is the background colour where nothing is covered. The covered pixels
    are lit CHUNK_POINTS at a time."""
    s = inputs
    height, width = frags.triangle.shape
    point_names = [nm for nm in names if split_term(nm)[0] != "background"]
    images = {nm: np.zeros((height, width, 3), dtype=np.float64) for nm in names}
    covered = frags.covered
    if "background" in images:
        images["background"][~covered] = np.asarray(s.background, dtype=np.float64)
    pixels = np.flatnonzero(covered)
    if not point_names or len(pixels) == 0:
        return images
    tri_back = s.back_rows("triangle")
    two_sided = bool((tri_back >= 0).any())
    sides = None
    if mode == "gouraud":
        # Gouraud's lit vertices, then interpolated (`shade._vertex_colours`).
        sides = _both_sides(s.positions, s.normals, s.vertex_material, s.back_rows("vertex"), s, point_names, rows,
                            two_sided, _colors(s, "vertex"))
    elif mode == "flat":
        if len(s.face_centroids) != len(s.face_material):
            raise ValueError("flat shading needs ShadingInputs with face centroids and normals (built for shading='flat')")
        sides = _both_sides(s.face_centroids, s.face_normals, s.face_material, s.back_rows("face"), s, point_names,
                            rows, two_sided, _colors(s, "face"))
    elif mode != "phong":
        raise ValueError(f"unknown shading mode {mode!r}")
    flat_images = {nm: images[nm].reshape(-1, 3) for nm in point_names}
    for start in range(0, len(pixels), CHUNK_POINTS):
        chunk = pixels[start:start + CHUNK_POINTS]
        values = _pixel_terms(frags, chunk, s, mode, point_names, rows, tri_back, sides)
        for nm in point_names:
            flat_images[nm][chunk] = values[nm]
    return images


def _pixel_terms(frags, pixels, s, mode: str, names, rows, tri_back, sides) -> dict:
    """{name: (n, 3)} at the covered pixels `pixels` (flat indices), as
    `shade.shade` shades them in `mode`."""
    t = frags.triangle.reshape(-1)[pixels]
    front = np.asarray(frags.front, dtype=np.bool_).reshape(-1)[pixels]
    w = frags.bary.reshape(-1, 3)[pixels]
    if mode == "phong":
        # Phong shading's interpolation (`shade._phong_numpy`): lighting starts at the weights.
        w = w.astype(s.dtype)
        corners = s.triangles[t]
        w0, w1, w2 = w[:, 0:1], w[:, 1:2], w[:, 2:3]
        p, nv = s.positions, s.normals
        pos = _mix3(w0, w1, w2, p[corners[:, 0]], p[corners[:, 1]], p[corners[:, 2]])
        nrm = _mix3(w0, w1, w2, nv[corners[:, 0]], nv[corners[:, 1]], nv[corners[:, 2]])
        sign, mat = python_function(for_precision(facing, s.precision))(front, s.triangle_material[t], tri_back[t])
        colors = _colors(s, "vertex")
        if colors is not None:
            # Interpolated as `shade._phong_numpy` does.
            colors = _mix3(w0, w1, w2, colors[corners[:, 0]], colors[corners[:, 1]], colors[corners[:, 2]])
        if getattr(s, "textured", False):
            # Times the diffuse maps, as the render's colour factors (`shade.texture_factors`).
            from rasterizer.shading.shade import texture_factors

            colors = texture_factors(frags.bary.reshape(-1, 3)[pixels], t, corners, mat, s.textures, colors)
        nrm = nrm * sign[:, None]
        surface = None
        if getattr(s, "surface_mapped", False):
            # The surface maps' factors and bent normals (`shade.surface_inputs`).
            from rasterizer.shading.shade import surface_inputs

            surface, nrm = surface_inputs(frags.bary.reshape(-1, 3)[pixels], t, corners, mat, sign, s.textures, nrm)
        return point_terms(pos, nrm, mat, s, names, rows, colors, surface=surface)
    sign, _ = python_function(facing)(front, 0, tri_back[t])
    back = (sign < 0)[:, None]
    front_terms, back_terms = sides
    if mode == "gouraud":
        corners = s.triangles[t]
        out = {}
        for nm in names:
            c = [np.where(back, back_terms[nm][corners[:, k]], front_terms[nm][corners[:, k]]) for k in range(3)]
            out[nm] = _mix3(w[:, 0:1], w[:, 1:2], w[:, 2:3], *c)
    else:
        f = s.triangle_face[t]
        out = {nm: np.where(back, back_terms[nm][f], front_terms[nm][f]) for nm in names}
    if getattr(s, "textured", False):
        # The diffuse maps scale the diffuse light per pixel (`shade.add_textured_diffuse`).
        from rasterizer.shading.shade import texture_factors

        _, mat = python_function(facing)(front, s.triangle_material[t], tri_back[t])
        factor = texture_factors(w, t, s.triangles[t], mat, s.textures, np.ones((len(t), 3)))
        for nm in names:
            if split_term(nm)[0] == "diffuse":
                out[nm] = out[nm] * factor
    if getattr(s, "surface_mapped", False):
        # The specular and ambient maps scale their terms per pixel (`shade._mapped_shares`).
        from rasterizer.shading.shade import surface_inputs

        _, mat = python_function(facing)(front, s.triangle_material[t], tri_back[t])
        factors, _ = surface_inputs(w, t, s.triangles[t], mat, np.ones(len(t)), s.textures, np.zeros((len(t), 3)))
        for nm in names:
            kind = split_term(nm)[0]
            if kind == "ambient":
                out[nm] = out[nm] * factors[:, 0:3]
            elif kind == "specular":
                out[nm] = out[nm] * factors[:, 3:6]
    return out


def _colors(s, which: str):
    """The kd factors (vertex colours) of 'vertex' or 'face' the shading reads, or None."""
    colors_of = getattr(s, "colors_of", None)
    return colors_of(which) if colors_of is not None and getattr(s, "colored", False) else None


def _both_sides(p, n, material, back_rows, s, names, rows, two_sided: bool, colors=None):
    """Front and back terms of lit vertices or faces, as `shade._back_colours`
    lights them: the back with -n and the back material (the front terms
    when nothing is two-sided)."""
    front = point_terms(p, n, material, s, names, rows, colors)
    if not two_sided:
        return front, front
    back_material = np.where(back_rows >= 0, back_rows, material).astype(np.int64)
    return front, point_terms(p, np.ascontiguousarray(-np.asarray(n)), back_material, s, names, rows, colors)


__all__ = ["POINT_TERMS", "light_rows", "point_terms", "fragment_terms"]
