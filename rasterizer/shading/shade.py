"""Shading: fragments to linear RGB radiance (flat, Gouraud, Phong shading).

  flat     one colour per polygon, lit at its centroid with its plane
           normal (seed 004 "Flat shading").
  gouraud  lighting evaluated at the vertices with the averaged vertex
           normals, colours interpolated across the triangle (seed 004).
  phong    positions and normals interpolated, the normal renormalized and
           lit per pixel (seed 004 "Phong shading").

Everything is in view space. Interpolation uses the fragments'
perspective-correct barycentrics. The Numba backend lights in batches
(`lighting_kernels.light_points`, through `shade_kernels`, with the
arguments in the bundles of `shading.bundles`); the NumPy backend is the
per-point reference, `illumination.illuminate` vectorized over the pixels
(or vertices) of one material at a time. Both call the same leaves in the
same order and agree bit for bit (tests/test_batch_lighting.py).

Fog is part of `illuminate`, so it follows the shading mode: per pixel for
Phong shading, per vertex for Gouraud (the fogged vertex colours are
interpolated, as OpenGL's per-vertex fog), per face (at the centroid) for
flat shading. Two-sided lighting (`illumination.facing`) picks, per pixel,
the front or back lighting of the visible triangle from `Fragments.front`:
Phong shading lights back faces with the negated normal and the back
material; Gouraud and flat shading light every vertex or face both ways
(only when something is two-sided) and pick per pixel, as OpenGL computes
front and back vertex colours and selects by the primitive's facing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rasterizer.jit import python_function
from rasterizer.shading.bundles import FRAME_COLUMNS, Lighting, Options, Textures, Triangles, Vertices, no_shadows, no_textures, screen_geometry
from rasterizer.shading.float32 import for_precision, shading_dtype
from rasterizer.shading.illumination import facing, illuminate
from rasterizer.shading.tables import DEFAULT_ENVIRONMENT
from rasterizer.shading.variants import ALL as ALL_TERMS
from rasterizer.shading.variants import SHADOWS as SHADOWS_BIT
from rasterizer.shading.variants import AMBIENT as AMBIENT_BIT
from rasterizer.shading.variants import SPECULAR as SPECULAR_BIT
from rasterizer.shading.variants import SURFACE_MAPS as SURFACE_MAPS_BIT
from rasterizer.shading.variants import TEXTURE as TEXTURE_BIT
from rasterizer.shading.variants import VERTEX_COLOR
from rasterizer.visibility.edges import mix3
from rasterizer.visibility.fragments import Fragments

_mix3 = python_function(mix3)

_numpy_bodies: dict = {}


def _numpy_body(fn, precision: str):
    """The NumPy path's plain Python `fn`, in the lighting precision."""
    key = (fn, precision)
    if key not in _numpy_bodies:
        _numpy_bodies[key] = python_function(for_precision(fn, precision))
    return _numpy_bodies[key]


@dataclass(frozen=True, eq=False)
class ShadingInputs:
    """View-space geometry and packed tables, as shading needs them."""

    triangles: np.ndarray  # (T, 3) int64
    triangle_face: np.ndarray  # (T,) int64
    triangle_material: np.ndarray  # (T,) int64
    positions: np.ndarray  # (V, 3) view space
    normals: np.ndarray  # (V, 3) view space, unit
    vertex_material: np.ndarray  # (V,)
    face_centroids: np.ndarray  # (F, 3) view space (the pipeline fills it for flat shading only)
    face_normals: np.ndarray  # (F, 3) view space (flat shading only, as face_centroids)
    face_material: np.ndarray  # (F,)
    materials: np.ndarray  # material table (shading.tables)
    lights: np.ndarray  # light table, view space
    global_ambient: np.ndarray  # (3,)
    background: np.ndarray  # (3,)
    # Lighting options (shading.tables): scene-wide environment row (viewer,
    # fog) and back-face material rows, -1 where one-sided. None: defaults
    # (local viewer, no fog, everything one-sided).
    environment: np.ndarray | None = None  # (ENV_COLUMNS,)
    triangle_back_material: np.ndarray | None = None  # (T,) int64
    face_back_material: np.ndarray | None = None  # (F,) int64
    vertex_back_material: np.ndarray | None = None  # (V,) int64
    # The plan's kernel variant (`shading.variants`): the terms compiled in.
    variant: int = ALL_TERMS
    # The float type of the lighting (`shading.float32`); the view-space
    # geometry and the tables above are in it (`in_precision`).
    precision: str = "float64"
    # Shadow maps and their views (`shading.shadow_lookup`), for the lights
    # whose light-table row names them; None: no light casts shadows.
    shadow_views: np.ndarray | None = None  # (S, SHADOW_COLUMNS)
    shadow_maps: np.ndarray | None = None  # (S, N, N)
    # Vertex colours as factors of kd (`pack`), in the lighting precision:
    # per vertex (V, 3), and per face (F, 3, flat shading only, as
    # face_centroids); None: no vertex colours (the VERTEX_COLOR bit is
    # then cleared, so no kernel reads them).
    vertex_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    # Texture coordinates and maps (`shading.texture_sample`, float64 at any
    # precision); None: no textures (the TEXTURE bit is then cleared).
    textures: Textures | None = None

    def __post_init__(self):
        if self.vertex_colors is None and self.variant & VERTEX_COLOR:
            object.__setattr__(self, "variant", self.variant & ~VERTEX_COLOR)
        if (self.textures is None or not self.variant & VERTEX_COLOR) and self.variant & TEXTURE_BIT:
            object.__setattr__(self, "variant", self.variant & ~TEXTURE_BIT)
        if self.textures is None and self.variant & SURFACE_MAPS_BIT:
            object.__setattr__(self, "variant", self.variant & ~SURFACE_MAPS_BIT)

    @property
    def textured(self) -> bool:
        """Whether shading samples diffuse maps (the TEXTURE bit)."""
        return bool(self.variant & TEXTURE_BIT)

    @property
    def surface_mapped(self) -> bool:
        """Whether shading reads specular, shininess, ambient or normal maps (the SURFACE_MAPS bit)."""
        return bool(self.variant & SURFACE_MAPS_BIT)

    @property
    def colored(self) -> bool:
        """Whether the lighting reads vertex colours (the VERTEX_COLOR bit)."""
        return bool(self.variant & VERTEX_COLOR)

    @property
    def dtype(self):
        return shading_dtype(self.precision)

    def env(self) -> np.ndarray:
        e = DEFAULT_ENVIRONMENT if self.environment is None else self.environment
        return np.ascontiguousarray(e, dtype=self.dtype)

    def ambient(self) -> np.ndarray:
        return np.ascontiguousarray(self.global_ambient, dtype=self.dtype)

    def in_precision(self, precision: str) -> "ShadingInputs":
        """These inputs for lighting in `precision`: the float arrays lighting
        reads (view-space points and normals, material, light and environment
        tables, ambient) cast to its dtype. Indices, the background and the
        resolve's geometry are unchanged."""
        dtype = shading_dtype(precision)

        def cast(a):
            return None if a is None else np.ascontiguousarray(a, dtype=dtype)

        return dataclasses.replace(
            self, precision=precision, positions=cast(self.positions), normals=cast(self.normals),
            face_centroids=cast(self.face_centroids), face_normals=cast(self.face_normals),
            materials=cast(self.materials), lights=cast(self.lights), global_ambient=cast(self.global_ambient),
            environment=cast(self.env()), shadow_views=cast(self.shadow_views), shadow_maps=cast(self.shadow_maps),
            vertex_colors=cast(self.vertex_colors), face_colors=cast(self.face_colors),
        )

    def kernel_bundles(self) -> tuple[Triangles, Vertices, Lighting]:
        """The shading kernels' bundles (`shading.bundles`) of these inputs:
        built here only, for renders and the warm-up alike."""
        triangles = Triangles(self.triangles, self.triangle_face, self.triangle_material, self.back_rows("triangle"))
        maps = self.textures if self.textured or self.surface_mapped else no_textures()
        return triangles, Vertices(self.positions, self.normals, self.colors_of("vertex"), *maps), self.lighting_bundle()

    def colors_of(self, which: str) -> np.ndarray:
        """The kd factors of 'vertex' or 'face' in the lighting precision;
        (0, 3) without vertex colours (the kernels' argument types stay one)."""
        colors = self.vertex_colors if which == "vertex" else self.face_colors
        if colors is None or not self.colored:
            return np.zeros((0, 3), dtype=self.dtype)
        return np.ascontiguousarray(colors, dtype=self.dtype)

    def lighting_bundle(self) -> Lighting:
        """What the lighting equation reads, in the lighting precision."""
        views, maps = self.shadows()
        return Lighting(self.materials, self.lights, self.ambient(), self.env(), views, maps)

    def shadows(self) -> tuple[np.ndarray, np.ndarray]:
        """(shadow views, shadow maps) in the lighting precision; empty when there are none."""
        if self.shadow_views is None:
            return no_shadows(self.dtype)
        return (np.ascontiguousarray(self.shadow_views, dtype=self.dtype),
                np.ascontiguousarray(self.shadow_maps, dtype=self.dtype))

    def shadow_factors(self, p: np.ndarray, n: np.ndarray):
        """The NumPy path's per-light shadow factors at view-space points p
        with normals n (`shadow_lookup.light_shadow_factors`), or None."""
        if self.shadow_views is None or not self.variant & SHADOWS_BIT:
            return None
        from rasterizer.shading.shadow_lookup import light_shadow_factors

        views, maps = self.shadows()
        return light_shadow_factors(p[:, 0], p[:, 1], p[:, 2], n[:, 0], n[:, 1], n[:, 2], self.lights, views, maps)

    def back_rows(self, which: str) -> np.ndarray:
        """Back material rows of 'triangle', 'face' or 'vertex'; -1 (one-sided) when not given."""
        rows = getattr(self, f"{which}_back_material")
        if rows is None:
            n = {"triangle": len(self.triangles), "face": len(self.face_material), "vertex": len(self.positions)}[which]
            return np.full(n, -1, dtype=np.int64)
        return np.ascontiguousarray(rows, dtype=np.int64)


def shade(frags: Fragments, inputs: ShadingInputs, mode: str, backend: str = "numba") -> tuple[np.ndarray, dict]:
    """Radiance image (H, W, 3) and shading stats (points lit)."""
    height, width = frags.triangle.shape
    out = np.empty((height, width, 3), dtype=np.float64)
    s = inputs
    ga = s.ambient()
    bg = np.ascontiguousarray(s.background, dtype=np.float64)
    env = s.env()
    front = np.ascontiguousarray(frags.front, dtype=np.bool_)
    triangles, vertices, lighting = s.kernel_bundles()
    tri_back = triangles.back_material
    two_sided = bool((tri_back >= 0).any())
    if mode == "phong":
        lit = int(frags.covered.sum())
        if backend == "numba":
            from rasterizer.shading import shade_kernels as k

            for_precision(k.shade_pixels_phong, s.precision)(frags.triangle, front, frags.bary, triangles, vertices,
                                                             lighting, bg, out, s.variant)
        else:
            _phong_numpy(frags, front, tri_back, s, ga, env, bg, out)
    elif mode == "gouraud":
        vertex_rgb, vertex_back, lit = _vertex_colours(s, backend, two_sided)
        vertex_rgb, vertex_back, shares = _mapped_shares(s, "vertex", backend, two_sided, vertex_rgb, vertex_back)
        if backend == "numba":
            from rasterizer.shading import shade_kernels as k

            k.interpolate_vertex_colors(frags.triangle, front, frags.bary, triangles, (vertex_rgb, vertex_back), bg, out)
        else:
            out[...] = bg
            cov = frags.covered
            t = frags.triangle[cov]
            corners = s.triangles[t]
            w = frags.bary[cov]
            sign, _ = _numpy_body(facing, "float64")(front[cov], 0, tri_back[t])
            back = (sign < 0)[:, None]
            rgb = [np.where(back, vertex_back[corners[:, c]], vertex_rgb[corners[:, c]]) for c in range(3)]
            out[cov] = _mix3(w[:, 0:1], w[:, 1:2], w[:, 2:3], *rgb)
        for map_rows, share in shares:
            add_textured_diffuse(frags, front, triangles, share, False, s, backend, out, map_rows)
    elif mode == "flat":
        face_rgb, face_back, lit = _face_colours(s, backend, two_sided)
        face_rgb, face_back, shares = _mapped_shares(s, "face", backend, two_sided, face_rgb, face_back)
        if backend == "numba":
            from rasterizer.shading import shade_kernels as k

            k.lookup_face_colors(frags.triangle, front, triangles, (face_rgb, face_back), bg, out)
        else:
            out[...] = bg
            cov = frags.covered
            t = frags.triangle[cov]
            sign, _ = _numpy_body(facing, "float64")(front[cov], 0, tri_back[t])
            f = s.triangle_face[t]
            out[cov] = np.where((sign < 0)[:, None], face_back[f], face_rgb[f])
        for map_rows, share in shares:
            add_textured_diffuse(frags, front, triangles, share, True, s, backend, out, map_rows)
    else:
        raise ValueError(f"unknown shading mode {mode!r}")
    return out, {"points_lit": lit}


def shade_visible(ids: np.ndarray, screen, inputs: ShadingInputs, mode: str, depth: np.ndarray | None = None):
    """Resolve and shade in one pass (Numba): from the fill's screen-triangle
    id per pixel (`zbuffer_visible`, `scanline_visible`) to (radiance
    (H, W, 3), window depth, face id, shading stats). The same bits as
    `resolve` then `shade` on the Numba backend, without the (H, W, 3)
    barycentric buffer between them. `depth`, if given, already holds the
    window depths (the z-buffer's fill buffer: the same values the resolve
    computes) and is returned as it is."""
    from rasterizer.shading import shade_kernels as k

    height, width = ids.shape
    from rasterizer import frame_buffers

    rgb = frame_buffers.empty((height, width, 3), np.float64)  # every pixel is written
    depth_known = depth is not None
    depth = frame_buffers.empty((height, width), np.float64) if depth is None else depth
    face = frame_buffers.empty((height, width), np.int64)
    s = inputs
    options = Options(np.ascontiguousarray(s.background, dtype=np.float64), depth_known)
    triangles, vertices, lighting = s.kernel_bundles()
    two_sided = bool((triangles.back_material >= 0).any())
    geometry = screen_geometry(screen)
    # Each kernel returns its covered pixels per row (a pass over the face ids less).
    if mode == "phong":
        covered_rows = for_precision(k.resolve_shade_phong, s.precision)(ids, geometry, triangles, vertices, lighting,
                                                                         options, rgb, depth, face, s.variant)
        lit = -1  # the covered pixels, counted below
    elif mode == "gouraud":
        vertex_rgb, vertex_back, lit = _vertex_colours(s, "numba", two_sided)
        vertex_rgb, vertex_back, shares = _mapped_shares(s, "vertex", "numba", two_sided, vertex_rgb, vertex_back)
        covered_rows = k.resolve_shade_gouraud(ids, geometry, triangles, (vertex_rgb, vertex_back), options, rgb, depth,
                                               face)
    elif mode == "flat":
        face_rgb, face_back, lit = _face_colours(s, "numba", two_sided)
        face_rgb, face_back, shares = _mapped_shares(s, "face", "numba", two_sided, face_rgb, face_back)
        covered_rows = k.resolve_shade_flat(ids, geometry, triangles, (face_rgb, face_back), options, rgb, depth, face)
    else:
        raise ValueError(f"unknown shading mode {mode!r}")
    if mode != "phong" and shares:
        # The mapped shares need each pixel's barycentrics: resolved here (the
        # same values the fused pass used), then added per pixel.
        from rasterizer.visibility.zbuffer import resolve

        frags = resolve(screen, ids, "numba")
        for map_rows, share in shares:
            add_textured_diffuse(frags, frags.front, triangles, share, mode == "flat", s, "numba", rgb, map_rows)
    covered = int(covered_rows.sum())
    return rgb, depth, face, {"points_lit": covered if lit < 0 else lit, "covered_pixels": covered}


def _mapped_shares(s: ShadingInputs, which: str, backend: str, two_sided: bool, front_rgb, back_rgb):
    """Gouraud's and flat shading's maps (docs/scene-format.md, "Textures" and
    "Specular, shininess, ambient and normal maps"): (rest front, rest back,
    [(map rows, (share front, share back)), ...]), where out = rest + the sum
    of each map times its share per pixel. Without maps: the light as lit and
    no shares. Diffuse maps alone: `_textured_share` (as before). Specular
    and ambient maps: their share is the lit term, the full light minus the
    light lit without the SPECULAR (AMBIENT) bit, where the material has
    such a map (0 elsewhere), and the rest is the light without it."""
    if s.textures is None or not (s.textured or s.surface_mapped):
        return front_rgb, back_rgb, []
    from rasterizer.shading.bundles import S_AMBIENT, S_SPECULAR

    shares = []
    if s.textured:
        front_rgb, back_rgb, diffuse = _textured_share(s, which, backend, two_sided, front_rgb, back_rgb)
        shares.append((s.textures.map_of_material, diffuse))
    if not s.surface_mapped:
        return front_rgb, back_rgb, shares
    if which == "vertex":
        p, n, material, colors = s.positions, s.normals, s.vertex_material, s.colors_of("vertex")
    else:
        p, n, material, colors = s.face_centroids, s.face_normals, s.face_material, s.colors_of("face")
    colors = colors if s.colored else None
    table = s.textures.surface_maps
    for column, bit in ((S_SPECULAR, SPECULAR_BIT), (S_AMBIENT, AMBIENT_BIT)):
        map_rows = np.ascontiguousarray(table[:, column])
        if not (map_rows >= 0).any() or not s.variant & bit:
            continue
        without = dataclasses.replace(s, variant=s.variant & ~bit)
        pair = []
        rests = []
        for side, rest in ((0, front_rgb), (1, back_rgb)):
            if side == 1 and not two_sided:
                pair.append(pair[0])
                rests.append(rests[0])
                continue
            rows = material if side == 0 else np.where(s.back_rows(which) >= 0, s.back_rows(which), material)
            mapped = (map_rows[rows] >= 0)[:, None]
            normals = n if side == 0 else np.ascontiguousarray(-n)
            full = shade_points(p, normals, rows.astype(np.int64), s, backend, colors=colors)
            term = np.where(mapped, full - shade_points(p, normals, rows.astype(np.int64), without, backend,
                                                          colors=colors), 0.0)
            pair.append(term)
            rests.append(rest - term)
        front_rgb, back_rgb = rests
        shares.append((map_rows, (pair[0], pair[1])))
    return front_rgb, back_rgb, shares


def _textured_share(s: ShadingInputs, which: str, backend: str, two_sided: bool, front_rgb, back_rgb):
    """Gouraud and flat shading with diffuse maps (docs/scene-format.md,
    "Textures"): the vertex or face light split into the rest, lit with a
    colour factor 0 where the (front or back) material has a map, and its
    diffuse share D = full - rest, which `add_textured_diffuse` multiplies
    by the map per pixel. Points without a map keep their full light and
    D = 0. Returns (rest front, rest back, (D front, D back))."""
    if which == "vertex":
        p, n, material, colors = s.positions, s.normals, s.vertex_material, s.colors_of("vertex")
    else:
        p, n, material, colors = s.face_centroids, s.face_normals, s.face_material, s.colors_of("face")
    has_map = s.textures.map_of_material
    shares = []
    for side, full in ((0, front_rgb), (1, back_rgb)):
        if side == 1 and not two_sided:
            shares.append(shares[0])
            continue
        rows = material if side == 0 else np.where(s.back_rows(which) >= 0, s.back_rows(which), material)
        mapped = has_map[rows] >= 0
        unmapped_colors = np.where(mapped[:, None], np.zeros_like(colors), colors)
        normals = n if side == 0 else np.ascontiguousarray(-n)
        rest = shade_points(p, normals, rows.astype(np.int64), s, backend, colors=unmapped_colors)
        rest[~mapped] = full[~mapped]
        shares.append((rest, full - rest))
    return shares[0][0], shares[1][0], (shares[0][1], shares[1][1])


def add_textured_diffuse(frags: Fragments, front, triangles: Triangles, diffuse, per_face: bool, s: ShadingInputs,
                         backend: str, out: np.ndarray, map_rows: np.ndarray | None = None) -> None:
    """out += t * D at every covered pixel of a material with a map
    (`map_rows`: each material row's texture, -1 for none; None: the diffuse
    maps) (`texture_sample.add_textured_diffuse`; NumPy: the same leaves on arrays)."""
    from rasterizer.shading import texture_sample as ts

    maps = s.textures
    if map_rows is None:
        map_rows = maps.map_of_material
    map_rows = np.ascontiguousarray(map_rows, dtype=np.int64)
    if backend == "numba":
        ts.add_textured_diffuse(frags.triangle, np.ascontiguousarray(front, dtype=np.bool_), frags.bary, triangles,
                                diffuse, per_face, maps, map_rows, out)
        return
    rows, cols = np.nonzero(frags.covered)
    t = frags.triangle[rows, cols]
    sign, m = _numpy_body(facing, "float64")(front[rows, cols], triangles.material[t], triangles.back_material[t])
    tex = map_rows[m]
    diffuse_texture = python_function(ts.diffuse_texture)
    for k in np.unique(tex[tex >= 0]):
        sel = tex == k
        r_, c_, t_ = rows[sel], cols[sel], t[sel]
        w = frags.bary[r_, c_]
        corners = triangles.corners[t_]
        rgb = diffuse_texture(w[:, 0], w[:, 1], w[:, 2], t_, corners[:, 0], corners[:, 1], corners[:, 2], int(k), maps)
        back = (sign[sel] < 0)[:, None]
        if per_face:
            f = triangles.face[t_]
            d = np.where(back, diffuse[1][f], diffuse[0][f])
        else:
            lit = [np.where(back, diffuse[1][corners[:, c]], diffuse[0][corners[:, c]]) for c in range(3)]
            d = _mix3(w[:, 0:1], w[:, 1:2], w[:, 2:3], *lit)
        out[r_, c_] = out[r_, c_] + np.stack(rgb, axis=1) * d


def _vertex_colours(s: ShadingInputs, backend: str, two_sided: bool):
    """Gouraud's lit vertices: front colours, back colours, points lit."""
    colors = s.colors_of("vertex") if s.colored else None
    vertex_rgb = shade_points(s.positions, s.normals, s.vertex_material, s, backend, colors=colors)
    vertex_back = _back_colours(s.positions, s.normals, s.vertex_material, s.back_rows("vertex"), vertex_rgb, s, backend,
                                two_sided, colors)
    return vertex_rgb, vertex_back, len(vertex_rgb) * (2 if two_sided else 1)


def _face_colours(s: ShadingInputs, backend: str, two_sided: bool):
    """Flat shading's lit face centroids: front colours, back colours, points lit."""
    if len(s.face_centroids) != len(s.face_material):
        raise ValueError("flat shading needs ShadingInputs with face centroids and normals (built for shading='flat')")
    colors = s.colors_of("face") if s.colored else None
    if colors is not None and len(colors) != len(s.face_material):
        raise ValueError("flat shading with vertex colours needs ShadingInputs with face colours")
    face_rgb = shade_points(s.face_centroids, s.face_normals, s.face_material, s, backend, colors=colors)
    face_back = _back_colours(s.face_centroids, s.face_normals, s.face_material, s.back_rows("face"), face_rgb, s,
                              backend, two_sided, colors)
    return face_rgb, face_back, len(face_rgb) * (2 if two_sided else 1)


def _back_colours(p, n, material, back_rows, front_rgb, s: ShadingInputs, backend: str, two_sided: bool,
                  colors=None) -> np.ndarray:
    """Back-face colours: lit with -n and the back material (front colours when nothing is two-sided)."""
    if not two_sided:
        return front_rgb
    back_material = np.where(back_rows >= 0, back_rows, material).astype(np.int64)
    return shade_points(p, np.ascontiguousarray(-n), back_material, s, backend, colors=colors)


def shade_points(p: np.ndarray, n: np.ndarray, material: np.ndarray, s: ShadingInputs, backend: str,
                 shadow: np.ndarray | None = None, colors: np.ndarray | None = None,
                 surface: np.ndarray | None = None) -> np.ndarray:
    """Radiance (N, 3) float64 at N view-space points, lit in `s.precision`.
    `shadow`: (L, N) shares of each light reaching each point, given by the
    caller (the ray cast's shadow rays); else from the inputs' shadow maps
    when there are any. `colors`: (N, 3) kd factors (vertex colours, read
    with the VERTEX_COLOR bit), or None. `surface`: (N, 7) factors of ka, ks
    and the shininess per point (the ray cast's surface maps,
    `passes.raycast_pass.hit_surface`; the NumPy backend only), or None:
    vertices and faces carry no per-point map factors."""
    colored = colors is not None and s.colored
    colors = np.ascontiguousarray(colors if colored else np.zeros((0, 3)), dtype=s.dtype)
    variant = s.variant if colored else s.variant & ~VERTEX_COLOR
    if surface is None:
        variant &= ~SURFACE_MAPS_BIT
    elif backend != "numpy":
        raise ValueError("per-point surface factors are lit by the NumPy backend only")
    else:
        surface = np.ascontiguousarray(surface, dtype=s.dtype)
    out = np.empty((len(p), 3), dtype=np.float64)
    ga = s.ambient()
    env = s.env()
    p = np.ascontiguousarray(p, dtype=s.dtype)
    n = np.ascontiguousarray(n, dtype=s.dtype)
    if backend == "numba":
        from rasterizer.shading import shade_kernels as k

        for_precision(k.light_points_in_parallel, s.precision)(p, n, colors, material, s.lighting_bundle(), out,
                                                                variant)
        return out
    _illuminate = _numpy_body(illuminate, s.precision)
    if shadow is None:
        shadow = s.shadow_factors(p, n)
    else:
        shadow = np.ascontiguousarray(shadow, dtype=s.dtype)
    for m in np.unique(material):
        sel = material == m
        q, v = p[sel], n[sel]
        color = (colors[sel, 0], colors[sel, 1], colors[sel, 2]) if colored else None
        factors = None if surface is None else tuple(surface[sel, c] for c in range(7))
        rgb = _illuminate(q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], s.materials, int(m), s.lights, *ga, env, variant,
                          None if shadow is None else shadow[:, sel], color, factors)
        out[sel] = np.stack(rgb, axis=1)
    return out


def _phong_numpy(frags: Fragments, front, tri_back, s: ShadingInputs, ga, env, bg: np.ndarray, out: np.ndarray) -> None:
    out[...] = bg
    rows, cols = np.nonzero(frags.covered)
    t = frags.triangle[rows, cols]
    w = frags.bary[rows, cols].astype(s.dtype)  # lighting starts here, as in `shading.shade_kernels.surface_point`
    corners = s.triangles[t]
    p = s.positions
    n = s.normals
    w0, w1, w2 = w[:, 0:1], w[:, 1:2], w[:, 2:3]
    pos = _mix3(w0, w1, w2, p[corners[:, 0]], p[corners[:, 1]], p[corners[:, 2]])
    nrm = _mix3(w0, w1, w2, n[corners[:, 0]], n[corners[:, 1]], n[corners[:, 2]])
    sign, mat = _numpy_body(facing, s.precision)(front[rows, cols], s.triangle_material[t], tri_back[t])
    nrm = nrm * sign[:, None]
    col = None
    if s.colored:
        # The colour factors interpolated as `shade_kernels.surface_color` does.
        c = s.colors_of("vertex")
        col = _mix3(w0, w1, w2, c[corners[:, 0]], c[corners[:, 1]], c[corners[:, 2]])
    if s.textured:
        # Times each material's diffuse map, as `texture_sample.modulate_diffuse` does.
        col = texture_factors(frags.bary[rows, cols], t, corners, mat, s.textures, col)
    factors = None
    if s.surface_mapped:
        # The surface maps' factors and bent normals, as `surface_maps.modulate_surface` does.
        factors, nrm = surface_inputs(frags.bary[rows, cols], t, corners, mat, sign, s.textures, nrm)
    _illuminate = _numpy_body(illuminate, s.precision)
    shadow = s.shadow_factors(pos, nrm)
    for m in np.unique(mat):
        sel = mat == m
        q, v = pos[sel], nrm[sel]
        color = None if col is None else (col[sel, 0], col[sel, 1], col[sel, 2])
        surface = None if factors is None else tuple(factors[sel, c] for c in range(7))
        rgb = _illuminate(q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], s.materials, int(m), s.lights, *ga, env, s.variant,
                          None if shadow is None else shadow[:, sel], color, surface)
        out[rows[sel], cols[sel]] = np.stack(rgb, axis=1)


def texture_factors(bary: np.ndarray, t: np.ndarray, corners: np.ndarray, mat: np.ndarray, maps: Textures,
                    factor: np.ndarray) -> np.ndarray:
    """The NumPy path's `texture_sample.modulate_diffuse`: the colour factors
    (N, 3) of N points (float64 barycentrics `bary` of packed triangles `t`
    with `corners`, lit with material rows `mat`) times their material's
    diffuse map, one texture at a time; the product in float64, rounded once
    into `factor`'s type."""
    from rasterizer.shading import texture_sample as ts

    tex_of_point = maps.map_of_material[mat]
    out = factor.copy()
    diffuse_texture = python_function(ts.diffuse_texture)
    for tex in np.unique(tex_of_point[tex_of_point >= 0]):
        sel = tex_of_point == tex
        b, c = bary[sel], corners[sel]
        rgb = diffuse_texture(b[:, 0], b[:, 1], b[:, 2], t[sel], c[:, 0], c[:, 1], c[:, 2], int(tex), maps)
        out[sel] = factor[sel].astype(np.float64) * np.stack(rgb, axis=1)
    return out


def surface_inputs(bary: np.ndarray, t: np.ndarray, corners: np.ndarray, mat: np.ndarray, sign: np.ndarray,
                   maps: Textures, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The NumPy path's `surface_maps.modulate_surface` for N points (float64
    barycentrics `bary` of packed triangles `t` with `corners`, lit with
    material rows `mat` and normal signs `sign`): their (N, 7) factors of ka,
    ks and the shininess in `normals`' type, and the signed normals (N, 3)
    bent by the normal maps, one material at a time."""
    from rasterizer.shading import surface_maps as sm
    from rasterizer.shading.bundles import S_NORMAL

    from rasterizer.shading.texture_sample import point_uv

    factors = np.ones((len(t), 7), dtype=normals.dtype)
    out = normals.copy()
    surface_factors = python_function(sm.surface_factors)
    bent_normal = python_function(sm.bent_normal)
    point = python_function(point_uv)
    for m in np.unique(mat):
        sel = mat == m
        b, c = bary[sel], corners[sel]
        at = point(b[:, 0], b[:, 1], b[:, 2], t[sel], c[:, 0], c[:, 1], c[:, 2], maps)
        factors[sel] = np.stack(np.broadcast_arrays(*surface_factors(int(m), maps, at)), axis=1)
        if maps.surface_maps[m, S_NORMAL] >= 0:
            sg = sign[sel].astype(np.float64)
            v = normals[sel].astype(np.float64) * sg[:, None]
            bent = bent_normal(b[:, 0], b[:, 1], b[:, 2], c[:, 0], c[:, 1], c[:, 2], int(m), maps, at,
                               v[:, 0], v[:, 1], v[:, 2])
            out[sel] = np.stack(bent, axis=1) * sg[:, None]
    return factors, out


def tiny_inputs(variant: int, precision: str) -> ShadingInputs:
    """One triangle's shading inputs, with the array types of a real frame
    (`passes.inputs.shading_inputs`): what the warm-up shades to compile (or
    load) the shading kernels of a variant and precision."""
    from rasterizer.shading.tables import LIGHT_COLUMNS, MATERIAL_COLUMNS

    one = np.zeros(1, dtype=np.int64)
    inputs = ShadingInputs(
        triangles=np.array([[0, 1, 2]], dtype=np.int64), triangle_face=one, triangle_material=one.copy(),
        positions=np.zeros((3, 3)), normals=np.tile(np.array([0.0, 0.0, 1.0]), (3, 1)),
        vertex_material=np.zeros(3, dtype=np.int64), face_centroids=np.zeros((1, 3)),
        face_normals=np.array([[0.0, 0.0, 1.0]]), face_material=one.copy(),
        materials=np.zeros((1, MATERIAL_COLUMNS)), lights=np.zeros((1, LIGHT_COLUMNS)), global_ambient=np.zeros(3),
        background=np.zeros(3), variant=variant,
    )
    if variant & (TEXTURE_BIT | SURFACE_MAPS_BIT):
        # One 1 x 1 texture on the one material (as its diffuse map with the
        # TEXTURE bit, as all its surface maps with SURFACE_MAPS): the texture
        # code's array types.
        from rasterizer.shading.bundles import SURFACE_COLUMNS

        diffuse = 0 if variant & TEXTURE_BIT else -1
        surface = 0 if variant & SURFACE_MAPS_BIT else -1
        inputs = dataclasses.replace(
            inputs, variant=variant | VERTEX_COLOR, vertex_colors=np.ones((3, 3)), face_colors=np.ones((1, 3)),
            textures=Textures(np.zeros((3, 2)), np.zeros((1, FRAME_COLUMNS)), np.full(1, diffuse, dtype=np.int64),
                              np.array([[0, 1, 0, 2]], dtype=np.int64), np.array([[1.0, 1.0, 0.0, 0.0]]),
                              np.array([[0, 1, 1]], dtype=np.int64), np.ones((1, 4), dtype=np.float32),
                              np.full((1, SURFACE_COLUMNS), surface, dtype=np.int64), np.ones(1),
                              np.tile(np.array([1.0, 0.0, 0.0, 1.0]), (3, 1))))
    return inputs if precision == "float64" else inputs.in_precision(precision)


def load_fragment_kernels(mode: str, variant: int, precision: str) -> None:
    """Compile (or load) the Numba shading of resolved Fragments in `mode`."""
    frags = Fragments.empty(2, 2)
    frags.triangle[0, 0] = 0
    shade(frags, tiny_inputs(variant, precision), mode, "numba")


def load_fused_kernels(mode: str, variant: int, precision: str) -> None:
    """Compile (or load) the Numba fused resolve-and-shade pass of `mode`."""
    from rasterizer.frontend.setup import tiny_screen

    shade_visible(np.zeros((2, 2), dtype=np.int64), tiny_screen(), tiny_inputs(variant, precision), mode)
