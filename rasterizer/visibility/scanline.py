"""Scanline visible-surface determination (seed 003, "Scanline Algorithm").

The scene-wide ET/AET engine: build the edge table and polygon table
(`visibility.edge_table`), scan every row with the active edge table and
span coherence (`visibility.scanline_kernels`), then the shared deferred resolve
(`visibility.zbuffer.resolve`) turns the per-pixel polygon ids into the
same `Fragments` the z-buffer produces, so shading is shared.

`scanline_trace` runs the same row kernel and returns, as plain data, the
edge table and for each requested row the AET contents, the spans and the
depth decisions, for notebooks to print or draw.
"""

from __future__ import annotations

import numpy as np

from rasterizer.conventions import NO_FACE, SUBPIXEL_SCALE
from rasterizer.jit import python_function
from rasterizer.visibility.edge_table import (
    EdgeTable,
    PolygonTable,
    build_edge_table,
    newell_plane,
    polygon_tables_from_triangles,
)
from rasterizer.visibility.fragments import Fragments
from rasterizer.frontend.setup import ScreenTriangles

ROWS_PER_BAND = 32
KIND_NAMES = ("single", "kept front", "ends agree", "split", "reused")
STAT_NAMES = ("depth_evaluations", "spans", "reused_orders", "reused_spans", "split_spans", "kept_front_spans", "aet_max")


def tables_from_screen(screen: ScreenTriangles) -> tuple[EdgeTable, PolygonTable]:
    n = len(screen)
    offsets = np.arange(0, 3 * n + 1, 3, dtype=np.int64)
    et = build_edge_table(screen.x.reshape(-1), screen.y.reshape(-1), offsets, screen.height)
    pt = polygon_tables_from_triangles(screen.x, screen.y, screen.z, screen.area)
    return et, pt


def scanline(screen: ScreenTriangles, backend: str = "numba", cutouts=None) -> Fragments:
    from rasterizer.visibility.zbuffer import resolve

    tri, stats = scanline_visible(screen, backend, cutouts)
    frags = resolve(screen, tri, backend, reuse=(tri, np.empty(tri.shape)))
    frags.stats.update(stats)
    frags.stats["fragments"] = int(frags.covered.sum())
    return frags


def scanline_visible(screen: ScreenTriangles, backend: str = "numba", cutouts=None):
    """The ET/AET walk alone: (screen-triangle id per pixel, -1 where empty;
    stats), for a resolve or a fused resolve-and-shade. With `cutouts`
    (`visibility.cutout.Cutouts`), `redecide_cut_out` then fixes the pixels
    whose kept polygon is cut out there."""
    from rasterizer.visibility import scanline_kernels as k

    et, pt = tables_from_screen(screen)
    height, width = screen.height, screen.width
    tri = np.full((height, width), NO_FACE, dtype=np.int64)
    args = (et.first_row, et.last_row, et.num, et.den, et.step, et.polygon, et.bucket,
            pt.x, pt.y, pt.z, pt.area, pt.z_min, pt.z_max)
    if backend == "numba":
        n_bands = (height + ROWS_PER_BAND - 1) // ROWS_PER_BAND
        stats = np.zeros((max(n_bands, 1), k.N_STATS), dtype=np.int64)
        k.scanline_fill(height, width, ROWS_PER_BAND, *args, tri, stats, aet_capacity(et, height))
    else:
        # The NumPy backend runs the same row kernel as plain Python: the
        # scanline walk is inherently sequential per row, so it is the slow,
        # readable reference for teaching (and for NUMBA_DISABLE_JIT runs).
        stats = np.zeros((1, k.N_STATS), dtype=np.int64)
        _scan_python(0, height, width, *args, tri, stats[0], aet_capacity(et, height), *_no_trace(height))
    totals = stats.sum(axis=0)
    totals[k.S_AET_MAX] = stats[:, k.S_AET_MAX].max()
    stats = {name: int(v) for name, v in zip(STAT_NAMES, totals)}
    stats.update({"edges": len(et), "triangles": len(screen)})
    if cutouts is not None:
        stats["cut_out_pixels"] = redecide_cut_out(screen, tri, backend, cutouts)
    return tri, stats


def redecide_cut_out(screen: ScreenTriangles, tri: np.ndarray, backend: str, cutouts) -> int:
    """Cut-outs after the walk: the span walk keeps the nearest polygon of
    each pixel; where that polygon's opacity map cuts it out at the pixel
    centre, the pixel shows the nearest polygon behind it that is not cut
    out, which spans cannot tell (the answer changes pixel by pixel inside
    a span). Those pixels alone take the z-buffer's answer with cut-outs
    (`zbuffer.zbuffer_visible`), so the scanline's image equals the
    z-buffer's; a frame with no cut-out winner runs no second fill.
    Returns the number of pixels re-decided (`tri` is updated in place)."""
    from rasterizer.visibility.cutout import cut_out_numpy
    from rasterizer.visibility.zbuffer import pixel_edges, zbuffer_visible

    row, col = np.nonzero(tri >= 0)
    t = tri[row, col]
    mapped = cutouts.texture[t] >= 0
    row, col, t = row[mapped], col[mapped], t[mapped]
    e0, e1, e2 = pixel_edges(screen, t, col, row)
    cut = cut_out_numpy(cutouts, screen.inv_w, t, e0, e1, e2)
    if not cut.any():
        return 0
    ids, _, _ = zbuffer_visible(screen, backend, cutouts)
    tri[row[cut], col[cut]] = ids[row[cut], col[cut]]
    return int(cut.sum())


def aet_capacity(et: EdgeTable, height: int) -> int:
    """The most edges active on any one row (exact): the AET's size bound."""
    if len(et) == 0:
        return 1
    starts = np.bincount(et.first_row, minlength=height + 1)
    ends = np.bincount(et.last_row + 1, minlength=height + 1)
    return int(max(np.max(np.cumsum(starts - ends)), 1))


def _scan_python(*args):
    from rasterizer.visibility import scanline_kernels as k

    return python_function(k.scan_band)(*args)


def _no_trace(height: int):
    empty = np.empty((0, 0), dtype=np.int64)
    n = np.empty(0, dtype=np.int64)
    return np.full(height, -1, dtype=np.int64), empty, empty, n, np.empty((0, 0, 5), dtype=np.int64), n


def scanline_trace(scene_or_polygons, rows, *, width=None, height=None, max_spans: int = 256) -> dict:
    """The engine's working, as plain data.

    `scene_or_polygons` is a `Scene` (its screen triangles are traced, at the
    scene's resolution) or a list of polygons, each a list of (x, y, z) with
    x, y in pixels (y down) and z the window depth; polygons need `width`
    and `height`. Returns {"edge_table": [...], "polygons": [...],
    "rows": {row: {"aet": [...], "spans": [...]}}, "stats": {...}}.
    """
    from rasterizer.visibility import scanline_kernels as k

    if hasattr(scene_or_polygons, "objects"):
        screen = _screen_of_scene(scene_or_polygons)
        et, pt = tables_from_screen(screen)
        height, width = screen.height, screen.width
    else:
        if width is None or height is None:
            raise ValueError("polygons need width= and height=")
        et, pt = _tables_from_polygons(scene_or_polygons, height)
    rows = sorted({int(r) for r in rows})
    trace_rows = np.full(height, -1, dtype=np.int64)
    for slot, r in enumerate(rows):
        if not 0 <= r < height:
            raise ValueError(f"row {r} is outside the image (0..{height - 1})")
        trace_rows[r] = slot
    n_edges = max(len(et), 1)
    tr_aet = np.zeros((len(rows), n_edges), dtype=np.int64)
    tr_aet_c = np.zeros((len(rows), n_edges), dtype=np.int64)
    tr_aet_n = np.zeros(len(rows), dtype=np.int64)
    tr_span = np.zeros((len(rows), max_spans, 5), dtype=np.int64)
    tr_span_n = np.zeros(len(rows), dtype=np.int64)
    tri = np.full((height, width), NO_FACE, dtype=np.int64)
    stats = np.zeros(k.N_STATS, dtype=np.int64)
    k.scan_band(
        0, height, width, et.first_row, et.last_row, et.num, et.den, et.step, et.polygon, et.bucket,
        pt.x, pt.y, pt.z, pt.area, pt.z_min, pt.z_max, tri, stats, aet_capacity(et, height),
        trace_rows, tr_aet, tr_aet_c, tr_aet_n, tr_span, tr_span_n,
    )
    increments = et.x_increment()
    edge_rows = [
        {
            "edge": e,
            "polygon": int(et.polygon[e]),
            "first_row": int(et.first_row[e]),
            "last_row": int(et.last_row[e]),
            "x_top": et.x_top[e] / SUBPIXEL_SCALE,
            "y_top": et.y_top[e] / SUBPIXEL_SCALE,
            "y_bottom": et.y_bottom[e] / SUBPIXEL_SCALE,
            "dx_per_row": float(increments[e]),
        }
        for e in range(len(et))
    ]
    traced = {}
    for slot, r in enumerate(rows):
        aet = [
            {"edge": int(tr_aet[slot, i]), "polygon": int(et.polygon[tr_aet[slot, i]]), "column": int(tr_aet_c[slot, i])}
            for i in range(tr_aet_n[slot])
        ]
        spans = [
            {
                "x0": int(s[0]),
                "x1": int(s[1]),
                "polygon": int(s[2]) if s[2] >= 0 else None,
                "decision": KIND_NAMES[s[3]],
                "depth_evaluations": int(s[4]),
            }
            for s in tr_span[slot, : min(tr_span_n[slot], max_spans)]
        ]
        traced[r] = {"aet": aet, "spans": spans, "truncated": bool(tr_span_n[slot] > max_spans)}
    planes = pt.planes()
    polygons = [
        {"polygon": p, "plane": [float(v) for v in planes[p]], "z_min": float(pt.z_min[p]), "z_max": float(pt.z_max[p])}
        for p in range(len(pt))
    ]
    return {
        "edge_table": edge_rows,
        "polygons": polygons,
        "rows": traced,
        "stats": {name: int(v) for name, v in zip(STAT_NAMES, stats)},
        "image": tri,
    }


def _screen_of_scene(scene) -> ScreenTriangles:
    from rasterizer.frontend.screen import scene_screen_triangles

    return scene_screen_triangles(scene)


def _tables_from_polygons(polygons, height: int) -> tuple[EdgeTable, PolygonTable]:
    """ET and PT of n-gons given in pixels. Non-planar n-gons are split into
    a fan (each triangle then has an unambiguous plane)."""
    split = []
    for poly in polygons:
        poly = np.asarray(poly, dtype=np.float64)
        if len(poly) < 3:
            continue
        plane = newell_plane(poly[:, 0], poly[:, 1], poly[:, 2])
        residual = np.abs(poly @ plane[:3] + plane[3])
        scale = max(np.linalg.norm(plane[:3]), 1e-300)
        if len(poly) > 3 and residual.max() / scale > 1e-9:
            split.extend(np.array([poly[0], poly[i], poly[i + 1]]) for i in range(1, len(poly) - 1))
        else:
            split.append(poly)
    xs, ys, offsets, tx, ty, tz, areas, zmin, zmax, planes = [], [], [0], [], [], [], [], [], [], []
    for poly in split:
        fx = np.rint(poly[:, 0] * SUBPIXEL_SCALE).astype(np.int64)
        fy = np.rint(poly[:, 1] * SUBPIXEL_SCALE).astype(np.int64)
        xs.append(fx)
        ys.append(fy)
        offsets.append(offsets[-1] + len(poly))
        # Depth from the largest-area vertex triple: the most stable plane.
        best, best_area, best_ijk = 0, -1, (0, 1, 2)
        n = len(poly)
        for i in range(n):
            for j in range(i + 1, n):
                for kk in range(j + 1, n):
                    a = int((fx[j] - fx[i]) * (fy[kk] - fy[i]) - (fx[kk] - fx[i]) * (fy[j] - fy[i]))
                    if abs(a) > best_area:
                        best_area, best_ijk, best = abs(a), (i, j, kk), a
        i, j, kk = best_ijk if best > 0 else (best_ijk[0], best_ijk[2], best_ijk[1])
        tx.append(fx[[i, j, kk]])
        ty.append(fy[[i, j, kk]])
        tz.append(poly[[i, j, kk], 2])
        areas.append(max(best_area, 1))
        zmin.append(poly[:, 2].min())
        zmax.append(poly[:, 2].max())
        planes.append(newell_plane(poly[:, 0], poly[:, 1], poly[:, 2]))
    if not split:
        et = build_edge_table(np.zeros(0), np.zeros(0), np.zeros(1), height)
        empty = np.zeros((0, 3))
        return et, PolygonTable(empty.astype(np.int64), empty.astype(np.int64), empty, np.zeros(0, np.int64),
                                np.zeros(0), np.zeros(0), np.zeros((0, 4)))
    et = build_edge_table(np.concatenate(xs), np.concatenate(ys), np.array(offsets), height)
    pt = PolygonTable(
        x=np.array(tx, dtype=np.int64),
        y=np.array(ty, dtype=np.int64),
        z=np.array(tz, dtype=np.float64),
        area=np.array(areas, dtype=np.int64),
        z_min=np.array(zmin),
        z_max=np.array(zmax),
        plane=np.array(planes),
    )
    return et, pt


def load_fill_kernel() -> None:
    """Compile (or load) the Numba ET/AET walk (the fused paths' visibility)."""
    from rasterizer.frontend.setup import tiny_screen

    scanline_visible(tiny_screen(), "numba")


def load_fragment_kernels() -> None:
    """Compile (or load) the Numba ET/AET walk and the shared resolve into Fragments."""
    from rasterizer.frontend.setup import tiny_screen

    scanline(tiny_screen(), "numba")
