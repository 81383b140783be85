"""Feeding screen-space input to every visibility path and backend.

The renderer's side of a comparison with `tests/exact_oracle.py`: pixel
coordinates are snapped with the renderer's own `setup.snap` (the oracle
snaps independently), set up with `setup_snapped`, and run through the
z-buffer, the scanline engine and the A-buffer (every surface opaque, one
coverage sample: its opaque cut is the visible surface) on the Numba and
NumPy backends.
"""

from __future__ import annotations

import numpy as np

PATHS = ("zbuffer", "scanline", "abuffer")
BACKENDS = ("numba", "numpy")
COMBOS = tuple((p, b) for p in PATHS for b in BACKENDS)
COMBO_IDS = tuple(f"{p}-{b}" for p, b in COMBOS)


def depths_array(depths, n: int) -> np.ndarray:
    """(n, 3) window depths from None, one per triangle or three per triangle."""
    if depths is None:
        return np.zeros((n, 3))
    rows = []
    for d in depths:
        d = np.asarray(d, dtype=np.float64).reshape(-1)
        rows.append(np.repeat(d, 3) if d.size == 1 else d)
    return np.asarray(rows, dtype=np.float64).reshape(n, 3)


def screen_of_pixels(triangles, depths=None, width: int = 16, height: int = 16):
    """ScreenTriangles of triangles given in pixels ((x, y) x 3 each), snapped by the renderer."""
    from rasterizer.frontend.setup import setup_snapped, snap

    xy = np.asarray([[[float(c) for c in v] for v in t] for t in triangles], dtype=np.float64).reshape(-1, 3, 2)
    n = len(xy)
    x, y = snap(xy[:, :, 0]), snap(xy[:, :, 1])
    return setup_snapped(x, y, depths_array(depths, n), None, None, None, width, height)


def screen_of_fixed(triangles, depths=None, width: int = 16, height: int = 16):
    """ScreenTriangles of triangles in integer 1/256-pixel units ((x, y) x 3 each)."""
    from rasterizer.frontend.setup import setup_snapped

    arr = np.asarray(triangles, dtype=np.int64).reshape(-1, 3, 2)
    return setup_snapped(arr[:, :, 0], arr[:, :, 1], depths_array(depths, len(arr)), None, None, None, width, height)


def visible(screen, path: str, backend: str):
    """(source triangle id (H, W), window depth (H, W)) of the visible surface."""
    if path == "zbuffer":
        from rasterizer.visibility.zbuffer import zbuffer

        f = zbuffer(screen, backend)
        return f.triangle, f.depth
    if path == "scanline":
        from rasterizer.visibility.scanline import scanline

        f = scanline(screen, backend)
        return f.triangle, f.depth
    if path == "abuffer":
        from rasterizer.visibility.abuffer import abuffer

        lists = abuffer(screen, np.ones(len(screen), dtype=bool), 1, 1, backend)
        assert int(lists.count.sum()) == 0, "opaque surfaces left fragments in the lists"
        source = np.append(screen.source, -1)  # cut_tri -1 (no cut) indexes the -1 appended here
        ids = source[lists.cut_tri]
        return ids, lists.cut_depth
    raise ValueError(path)


def render_pixels(triangles, depths, width, height, path, backend):
    return visible(screen_of_pixels(triangles, depths, width, height), path, backend)


def render_fixed(triangles, depths, width, height, path, backend):
    return visible(screen_of_fixed(triangles, depths, width, height), path, backend)


def coverage_count_fixed(triangles, width, height, path, backend) -> np.ndarray:
    """How many of the triangles cover each pixel centre, each rendered on its own."""
    count = np.zeros((height, width), dtype=np.int64)
    for t in triangles:
        ids, _ = render_fixed([t], None, width, height, path, backend)
        count += ids >= 0
    return count


def oracle_of_screen(screen, *, col0=0, row0=0, width=None, height=None):
    """The exact oracle run on a renderer's ScreenTriangles (its snapped integers and depths),
    with ids translated to source ids: for checking later stages (clipping, setup) output."""
    from tests import exact_oracle as eo

    tris = [eo.from_fixed(screen.x[t], screen.y[t]) for t in range(len(screen))]
    depths = [tuple(float(v) for v in screen.z[t]) for t in range(len(screen))]
    img = eo.rasterize(tris, width or screen.width, height or screen.height, depths, col0=col0, row0=row0)
    ids = np.append(screen.source, -1)[img.ids_array()]
    return img, ids


def shading_tables(case, model):
    """Material and light tables of a catalogue `shade` case, validated through
    `scene_from_dict`, in view space (the eye at the origin: view = world)."""
    import rasterizer as rz
    from rasterizer.shading.tables import light_table, material_table

    d = case.data
    scene = rz.scene_from_dict({"materials": {"m": {**d["material"], "model": model}}, "lights": d["lights"]})
    return material_table([scene.materials["m"]]), light_table(scene.lights, np.eye(4))
