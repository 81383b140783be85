"""The A-buffer: per-pixel depth-sorted fragment lists (seed 000).

`abuffer` builds, per pixel, the nearest opaque fragment covering the whole
pixel (the cut) and the list of at most K other fragments in front of it,
sorted nearest first, each with its coverage mask (`visibility.abuffer_kernels` for
the algorithm). Overflow policy: the K nearest are kept and the rest are
dropped -- deterministically, since the lists hold exactly the K nearest in
(depth, triangle id) order whatever the submission order -- and every
dropped fragment is counted in `stats["dropped_fragments"]`, with the
pixels that lost any in `stats["overflow_pixels"]`. Memory is bounded and
reported: (K + 1) layers of depth (8 bytes), triangle id (8) and mask (8)
per pixel and two counts, `stats["abuffer_bytes"]` (the arrays' own sizes);
compositing adds a colour and an opacity per layer
(`stats["abuffer_composite_bytes"]`).

The NumPy backend is the oracle: it collects every fragment, sorts them
per pixel and keeps the nearest, with no insertion logic at all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from rasterizer.conventions import DEPTH_EMPTY, NO_FACE, SUBPIXEL_BITS, SUBPIXEL_SCALE
from rasterizer.jit import python_function
from rasterizer.visibility import edges
from rasterizer.frontend.setup import ScreenTriangles

COVERAGE_SAMPLES = (1, 2, 4, 8)  # per axis; n * n <= 64 bits of mask
ROWS_PER_BAND = 16

_edge = python_function(edges.edge_function)
_depth = python_function(edges.screen_depth)


@dataclass
class FragmentLists:
    cut_tri: np.ndarray  # (H, W) int64 screen triangle of the opaque cut, -1 where none
    cut_depth: np.ndarray  # (H, W) float64, inf where none
    tri: np.ndarray  # (H, W, K) int64 screen triangle ids, nearest first
    depth: np.ndarray  # (H, W, K) float64
    mask: np.ndarray  # (H, W, K) uint64 coverage masks
    count: np.ndarray  # (H, W) int64 stored fragments per pixel
    dropped: np.ndarray  # (H, W) int64 fragments dropped by the capacity
    samples: int  # coverage samples per axis
    stats: dict = field(default_factory=dict)

    @property
    def full_mask(self) -> int:
        return (1 << (self.samples * self.samples)) - 1

    @property
    def nbytes(self) -> int:
        """Bytes the lists' arrays hold."""
        return sum(a.nbytes for a in (self.cut_tri, self.cut_depth, self.tri, self.depth, self.mask, self.count,
                                      self.dropped))


def empty_lists(height: int, width: int, layers: int, samples: int) -> FragmentLists:
    return FragmentLists(
        cut_tri=np.full((height, width), NO_FACE, dtype=np.int64),
        cut_depth=np.full((height, width), DEPTH_EMPTY),
        tri=np.full((height, width, layers), NO_FACE, dtype=np.int64),
        depth=np.full((height, width, layers), DEPTH_EMPTY),
        mask=np.zeros((height, width, layers), dtype=np.uint64),
        count=np.zeros((height, width), dtype=np.int64),
        dropped=np.zeros((height, width), dtype=np.int64),
        samples=samples,
    )


def abuffer(screen: ScreenTriangles, opaque: np.ndarray, layers: int = 8, samples: int = 1,
            backend: str = "numba", cutouts=None) -> FragmentLists:
    """Fragment lists of screen triangles; `opaque[t]` per screen triangle.
    `cutouts` (`visibility.cutout.Cutouts`, or None): coverage samples an
    opacity map cuts out are removed from their fragments (a kernel of its own)."""
    if samples not in COVERAGE_SAMPLES:
        raise ValueError(f"coverage samples per axis must be one of {COVERAGE_SAMPLES}")
    if layers < 1:
        raise ValueError("the A-buffer needs at least one layer")
    height, width = screen.height, screen.width
    lists = empty_lists(height, width, layers, samples)
    opaque = np.ascontiguousarray(opaque, dtype=np.bool_)
    full = (1 << (samples * samples)) - 1
    bbox = coverage_bbox(screen, samples)
    if backend == "numba":
        from rasterizer.visibility import abuffer_kernels as k

        if cutouts is not None:
            from rasterizer.visibility.cutout_kernels import abuffer_fill_cutout

            fill = partial(abuffer_fill_cutout, screen.x, screen.y, screen.z, screen.area, screen.bias, bbox,
                           screen.inv_w, cutouts)
        else:
            fill = partial(k.abuffer_fill, screen.x, screen.y, screen.z, screen.area, screen.bias, bbox)
        fill(
            opaque, samples,
            np.uint64(full), ROWS_PER_BAND, lists.cut_depth, lists.cut_tri, lists.depth, lists.tri,
            lists.mask, lists.count, lists.dropped,
        )
    else:
        _fill_oracle(screen, opaque, lists, bbox, cutouts)
    lists.stats.update(
        {
            "abuffer_layers": layers,
            "coverage_samples": samples * samples,
            "stored_fragments": int(lists.count.sum()),
            "dropped_fragments": int(lists.dropped.sum()),
            "overflow_pixels": int((lists.dropped > 0).sum()),
            "abuffer_bytes": lists.nbytes,
        }
    )
    return lists


def coverage_bbox(screen: ScreenTriangles, samples: int) -> np.ndarray:
    """Pixels a triangle may cover some sample of. With one sample this is
    setup's box of covered pixel centres; with more, every pixel the
    triangle's bounding box touches."""
    if samples == 1:
        return screen.bbox
    bbox = np.empty_like(screen.bbox)
    bbox[:, 0] = np.maximum(screen.x.min(axis=1) >> SUBPIXEL_BITS, 0)
    bbox[:, 1] = np.minimum(screen.x.max(axis=1) >> SUBPIXEL_BITS, screen.width - 1)
    bbox[:, 2] = np.maximum(screen.y.min(axis=1) >> SUBPIXEL_BITS, 0)
    bbox[:, 3] = np.minimum(screen.y.max(axis=1) >> SUBPIXEL_BITS, screen.height - 1)
    return np.ascontiguousarray(bbox)


def fragments_of(screen: ScreenTriangles, samples: int, bbox: np.ndarray, cutouts=None):
    """Every (triangle, pixel) fragment with a non-empty coverage mask:
    (t, col, row, mask, centre depth), in triangle order; with `cutouts`,
    the samples an opacity map cuts out are not covered."""
    ids = np.arange(len(screen))
    box_w = bbox[:, 1] - bbox[:, 0] + 1
    box_n = box_w * (bbox[:, 3] - bbox[:, 2] + 1)
    t = np.repeat(ids, box_n)
    local = np.arange(len(t)) - np.repeat(np.cumsum(box_n) - box_n, box_n)
    bw = np.repeat(box_w, box_n)
    col = np.repeat(bbox[:, 0], box_n) + local % bw
    row = np.repeat(bbox[:, 2], box_n) + local // bw
    x, y, b = screen.x[t], screen.y[t], screen.bias[t]
    step = SUBPIXEL_SCALE // samples
    mask = np.zeros(len(t), dtype=np.uint64)
    bit = 0
    for sj in range(samples):
        py = (row << SUBPIXEL_BITS) + sj * step + step // 2
        for si in range(samples):
            px = (col << SUBPIXEL_BITS) + si * step + step // 2
            s0 = _edge(x[:, 1], y[:, 1], x[:, 2], y[:, 2], px, py)
            s1 = _edge(x[:, 2], y[:, 2], x[:, 0], y[:, 0], px, py)
            s2 = _edge(x[:, 0], y[:, 0], x[:, 1], y[:, 1], px, py)
            inside = (s0 + b[:, 0] >= 0) & (s1 + b[:, 1] >= 0) & (s2 + b[:, 2] >= 0)
            if cutouts is not None:
                from rasterizer.visibility.cutout import cut_out_numpy

                at = np.flatnonzero(inside)
                inside[at] = ~cut_out_numpy(cutouts, screen.inv_w, t[at], s0[at], s1[at], s2[at])
            mask |= inside.astype(np.uint64) << np.uint64(bit)
            bit += 1
    keep = mask != 0
    t, col, row, mask = t[keep], col[keep], row[keep], mask[keep]
    x, y, z = screen.x[t], screen.y[t], screen.z[t]
    px = (col << SUBPIXEL_BITS) + SUBPIXEL_SCALE // 2
    py = (row << SUBPIXEL_BITS) + SUBPIXEL_SCALE // 2
    e0 = _edge(x[:, 1], y[:, 1], x[:, 2], y[:, 2], px, py)
    e1 = _edge(x[:, 2], y[:, 2], x[:, 0], y[:, 0], px, py)
    e2 = _edge(x[:, 0], y[:, 0], x[:, 1], y[:, 1], px, py)
    d = _depth(e0, e1, e2, z[:, 0], z[:, 1], z[:, 2], screen.area[t])
    outside = (e0 < 0) | (e1 < 0) | (e2 < 0)
    d = np.where(outside, np.clip(d, z.min(axis=1), z.max(axis=1)), d)
    return t, col, row, mask, d


def _fill_oracle(screen: ScreenTriangles, opaque: np.ndarray, lists: FragmentLists, bbox, cutouts=None) -> None:
    """Collect every fragment, sort per pixel, cut at the nearest full opaque one, keep K."""
    height, width, layers = lists.tri.shape
    t, col, row, mask, d = fragments_of(screen, lists.samples, bbox, cutouts)
    pix = row * width + col
    order = np.lexsort((t, d, pix))
    t, pix, mask, d = t[order], pix[order], mask[order], d[order]
    full = np.uint64(lists.full_mask)
    is_cut = opaque[t] & (mask == full)
    # The first full opaque fragment of each pixel (in depth order) is the cut.
    starts = np.ones(len(pix), dtype=bool)
    starts[1:] = pix[1:] != pix[:-1]
    group = np.cumsum(starts) - 1
    cut_seen = np.zeros(len(pix), dtype=np.int64)
    if len(pix):
        cum = np.cumsum(is_cut)
        before_group = np.zeros(group.max() + 1, dtype=np.int64)
        first_idx = np.flatnonzero(starts)
        before_group[:] = (cum - is_cut)[first_idx]
        cut_seen = cum - before_group[group]  # cuts up to and including this fragment
    first_cut = is_cut & (cut_seen == 1)
    cut_flat_tri, cut_flat_depth = lists.cut_tri.reshape(-1), lists.cut_depth.reshape(-1)
    cut_flat_tri[pix[first_cut]] = t[first_cut]
    cut_flat_depth[pix[first_cut]] = d[first_cut]
    in_front = (cut_seen == 0)
    t, pix, mask, d, group = t[in_front], pix[in_front], mask[in_front], d[in_front], group[in_front]
    # Rank within the pixel, nearest first.
    starts = np.ones(len(pix), dtype=bool)
    starts[1:] = pix[1:] != pix[:-1]
    first = np.flatnonzero(starts)
    rank = np.arange(len(pix)) - np.repeat(first, np.diff(np.r_[first, len(pix)]))
    kept = rank < layers
    count = np.bincount(pix, minlength=height * width)
    lists.count.reshape(-1)[:] = np.minimum(count, layers)
    lists.dropped.reshape(-1)[:] = np.maximum(count - layers, 0)
    flat = pix[kept] * layers + rank[kept]
    lists.tri.reshape(-1)[flat] = t[kept]
    lists.depth.reshape(-1)[flat] = d[kept]
    lists.mask.reshape(-1)[flat] = mask[kept]


def load_kernels(cutouts: bool = False) -> None:
    """Compile (or load) the Numba A-buffer fill, for single and multi-sample
    coverage masks, and its compositing (and the fill with cut-outs: `cutouts`)."""
    from rasterizer.frontend.setup import tiny_screen
    from rasterizer.visibility.abuffer_kernels import composite

    screen = tiny_screen()
    for samples in (1, 2):
        lists = abuffer(screen, np.array([False]), 2, samples, "numba")
    if cutouts:
        from rasterizer.visibility.cutout import tiny_cutouts

        for samples in (1, 2):
            abuffer(screen, np.array([False]), 2, samples, "numba", tiny_cutouts(len(screen)))
    composite(lists.count, lists.mask, np.zeros((2, 2, 2, 3)), np.zeros((2, 2, 2)), lists.cut_tri,
              np.zeros((2, 2, 3)), np.zeros(3), 4, np.empty((2, 2, 3)))
