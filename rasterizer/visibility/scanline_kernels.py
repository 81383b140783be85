"""Numba driver of the scanline visible-surface engine (seed 003).

Per scanline row: update the active edge table (insert the ET bucket,
evaluate each edge's column c exactly, re-sort by c where edges crossed,
retire finished edges), then walk the spans between consecutive edges,
toggling each polygon's in/out flag, and decide the visible polygon of each
span with the seed's coherence:

  * depth is computed only where the set of polygons changes (on entering
    or leaving a polygon), at the span's two end pixels, never per pixel;
  * a span with one polygon needs no depth at all;
  * when the current front polygon stays in the span and is provably in
    front of every other polygon of it (its largest depth is below their
    smallest: it cannot be crossed anywhere), no depth is computed -- this
    covers the seed's "leaving an obscured polygon" case and entering a
    polygon behind the front one;
  * when the same edges are active in the same order as on the previous
    row, each span whose decision was provably valid (as above) reuses it.

Beyond the textbook's no-penetration assumption: when the nearest polygon
differs between a span's two ends, two planes cross inside it
(interpenetration, cyclic overlap), and the span is split: depths are
evaluated per pixel there. When the nearest is the same at both ends, it is
nearest across the whole span, because depth is linear along the row --
provided it is nearer by more than the rounding of the computed depths
(`_rounding_margin`); coplanar and nearly coplanar polygons (decals,
coincident sheets) are split too, so every pixel gets exactly the
z-buffer's choice, ties included.

Depth at a pixel is `visibility.edges.screen_depth` of the polygon's vertex
triple, the z-buffer's own formula, and ties go to the lower polygon id, as
in the z-buffer. Rows are processed in bands in parallel; each band owns
its rows and its own AET, so there is one writer per pixel.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_SCALE
from rasterizer.jit import jit
from rasterizer.visibility.edges import DEPTH_ROUNDING, edge_function, screen_depth

# Decision kinds recorded per span (trace and stats).
SINGLE, KEPT_FRONT, ENDS_AGREE, SPLIT, REUSED = 0, 1, 2, 3, 4
# Stats slots.
S_DEPTH_EVALS, S_SPANS, S_REUSED_ORDERS, S_REUSED_SPANS, S_SPLIT_SPANS, S_KEPT_FRONT, S_AET_MAX = range(7)
N_STATS = 7
#: Four times the per-depth rounding bound, in units of max|z| (`_rounding_margin`).
TIE_MARGIN = 4.0 * DEPTH_ROUNDING


@jit
def polygon_depth(p, col, row, px_, py_, pz_, parea):
    """Window depth of polygon p at the centre of pixel (col, row)."""
    qx = col * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    qy = row * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    e0 = edge_function(px_[p, 1], py_[p, 1], px_[p, 2], py_[p, 2], qx, qy)
    e1 = edge_function(px_[p, 2], py_[p, 2], px_[p, 0], py_[p, 0], qx, qy)
    e2 = edge_function(px_[p, 0], py_[p, 0], px_[p, 1], py_[p, 1], qx, qy)
    return screen_depth(e0, e1, e2, pz_[p, 0], pz_[p, 1], pz_[p, 2], parea[p])


@jit
def _nearest(act, n_act, col, row, px_, py_, pz_, parea):
    """Nearest active polygon at one pixel, ties to the lower id, and its
    margin: how much nearer it is than the next one (inf when alone)."""
    best = -1
    best_d = np.inf
    second_d = np.inf
    for i in range(n_act):
        p = act[i]
        d = polygon_depth(p, col, row, px_, py_, pz_, parea)
        if d < best_d or (d == best_d and p < best):
            second_d = best_d
            best_d = d
            best = p
        elif d < second_d:
            second_d = d
    return best, second_d - best_d


@jit
def _rounding_margin(act, n_act, z_min, z_max):
    """A margin that a computed depth gap must exceed at both ends of a span
    for the nearest polygon to be the nearest at every pixel between them.

    The exact depths are linear along the row, so a gap that is positive at
    both ends is positive in between; the computed ones carry a rounding
    error of at most DEPTH_ROUNDING max|z| each (`edges.screen_depth`). A
    computed gap above four times that bound at both ends keeps every
    computed gap in the span positive, so the per-pixel choice (the
    z-buffer's) is the same; below it the span is decided per pixel."""
    z_abs = 0.0
    for i in range(n_act):
        p = act[i]
        z_abs = max(z_abs, max(abs(z_min[p]), abs(z_max[p])))
    return TIE_MARGIN * z_abs


@jit
def _separated(front, act, n_act, z_min, z_max):
    """True when `front` lies wholly in front of every other active polygon:
    its largest corner depth is below their smallest by more than the
    rounding of the computed depths (`edges.DEPTH_ROUNDING`), so its computed
    depth is below theirs at every pixel, as the z-buffer would find."""
    for i in range(n_act):
        p = act[i]
        if p == front:
            continue
        slack = DEPTH_ROUNDING * (max(abs(z_min[front]), abs(z_max[front])) + max(abs(z_min[p]), abs(z_max[p])))
        if not (z_max[front] + slack < z_min[p]):
            return False
    return True


@jit
def scan_band(
    row_lo, row_hi, width,
    e_first, e_last, e_num, e_den, e_step, e_poly, bucket,
    px_, py_, pz_, parea, z_min, z_max,
    out, stats, capacity,
    trace_rows, tr_aet, tr_aet_c, tr_aet_n, tr_span, tr_span_n,
):
    """Scan rows row_lo..row_hi-1 into `out` (polygon id per pixel, -1 empty).

    `capacity` bounds the number of simultaneously active edges (computed
    exactly by the caller), so per-band memory is O(capacity + polygons).

    `trace_rows[r] = slot >= 0` asks for row r's AET (edge ids, columns) and
    spans (x0, x1, polygon, kind, depth evaluations) to be recorded in slot."""
    n_poly = parea.shape[0]
    aet = np.empty(capacity, dtype=np.int64)
    col_of = np.empty(capacity, dtype=np.int64)  # column of the edge in the same AET slot
    merged = np.empty(capacity, dtype=np.int64)
    merged_c = np.empty(capacity, dtype=np.int64)
    n = 0
    # AET at the band's first row: edges that started above it and are still active.
    for e in range(bucket[row_lo]):
        if e_last[e] >= row_lo:
            aet[n] = e
            n += 1
    inside = np.zeros(n_poly, dtype=np.uint8)
    act = np.empty(n_poly, dtype=np.int64)
    act_pos = np.full(n_poly, -1, dtype=np.int64)
    prev_aet = np.empty(capacity, dtype=np.int64)
    prev_n = -1
    prev_poly = np.empty(capacity, dtype=np.int64)
    prev_valid = np.zeros(capacity, dtype=np.uint8)
    cur_poly = np.empty(capacity, dtype=np.int64)
    cur_valid = np.zeros(capacity, dtype=np.uint8)

    for row in range(row_lo, row_hi):
        # 1. Exact column of every edge already active on this row.
        for k in range(n):
            e = aet[k]
            num = e_num[e] + (row - e_first[e]) * e_step[e]
            col_of[k] = -((-num) // e_den[e])
        # 2. Re-sort by (column, edge id) where edges crossed since the last
        #    row: insertion sort, linear on an AET that is nearly sorted.
        for k in range(1, n):
            e = aet[k]
            c = col_of[k]
            m = k - 1
            while m >= 0 and (col_of[m] > c or (col_of[m] == c and aet[m] > e)):
                aet[m + 1] = aet[m]
                col_of[m + 1] = col_of[m]
                m -= 1
            aet[m + 1] = e
            col_of[m + 1] = c
        # 3. Merge this row's ET bucket, already sorted by (column, id) in the
        #    ET: linear in the AET's size, so many new edges per row never
        #    make a row quadratic.
        b0 = bucket[row]
        b1 = bucket[row + 1]
        if b1 > b0:
            i = 0
            j = b0
            m = 0
            while i < n or j < b1:
                take_new = False
                if j < b1:
                    cj = -((-e_num[j]) // e_den[j])
                    if i >= n or cj < col_of[i] or (cj == col_of[i] and j < aet[i]):
                        take_new = True
                if take_new:
                    merged[m] = j
                    merged_c[m] = cj
                    j += 1
                else:
                    merged[m] = aet[i]
                    merged_c[m] = col_of[i]
                    i += 1
                m += 1
            n = m
            for k in range(n):
                aet[k] = merged[k]
                col_of[k] = merged_c[k]
        if n > stats[S_AET_MAX]:
            stats[S_AET_MAX] = n

        same_order = n == prev_n
        if same_order:
            for k in range(n):
                if aet[k] != prev_aet[k]:
                    same_order = False
                    break
        slot = trace_rows[row]
        if slot >= 0:
            tr_aet_n[slot] = n
            for k in range(n):
                tr_aet[slot, k] = aet[k]
                tr_aet_c[slot, k] = col_of[k]
            tr_span_n[slot] = 0

        # 4. Walk the spans, toggling in/out flags.
        n_act = 0
        front = -1
        for k in range(n):
            e = aet[k]
            p = e_poly[e]
            if inside[p] == 0:
                inside[p] = 1
                act[n_act] = p
                act_pos[p] = n_act
                n_act += 1
            else:
                inside[p] = 0
                i = act_pos[p]
                n_act -= 1
                last = act[n_act]
                act[i] = last
                act_pos[last] = i
                act_pos[p] = -1
            cur_valid[k] = 0
            cur_poly[k] = -1
            if k + 1 >= n or n_act == 0:
                front = -1 if n_act == 0 else front
                continue
            x0 = max(col_of[k], 0)
            x1 = min(col_of[k + 1], width)
            if x1 <= x0:
                continue
            stats[S_SPANS] += 1
            evals = 0
            kind = SINGLE
            if n_act == 1:
                visible = act[0]
                cur_valid[k] = 1
            elif same_order and prev_valid[k] == 1:
                visible = prev_poly[k]
                kind = REUSED
                cur_valid[k] = 1
                stats[S_REUSED_SPANS] += 1
            elif front >= 0 and inside[front] == 1 and _separated(front, act, n_act, z_min, z_max):
                visible = front
                kind = KEPT_FRONT
                cur_valid[k] = 1
                stats[S_KEPT_FRONT] += 1
            else:
                left, gap_left = _nearest(act, n_act, x0, row, px_, py_, pz_, parea)
                right, gap_right = _nearest(act, n_act, x1 - 1, row, px_, py_, pz_, parea)
                evals = 2 * n_act
                if left == right and min(gap_left, gap_right) > _rounding_margin(act, n_act, z_min, z_max):
                    visible = left
                    kind = ENDS_AGREE
                    cur_valid[k] = 1 if _separated(left, act, n_act, z_min, z_max) else 0
                else:
                    visible = -2  # split: decided per pixel below
                    kind = SPLIT
                    stats[S_SPLIT_SPANS] += 1
            if visible == -2:
                for col in range(x0, x1):
                    out[row - row_lo, col] = _nearest(act, n_act, col, row, px_, py_, pz_, parea)[0]
                evals += (x1 - x0 - 2) * n_act if x1 - x0 > 2 else 0
                front = out[row - row_lo, x1 - 1]
            else:
                for col in range(x0, x1):
                    out[row - row_lo, col] = visible
                front = visible
            cur_poly[k] = visible
            stats[S_DEPTH_EVALS] += evals
            if slot >= 0:
                s = tr_span_n[slot]
                if s < tr_span.shape[1]:
                    tr_span[slot, s, 0] = x0
                    tr_span[slot, s, 1] = x1
                    tr_span[slot, s, 2] = visible
                    tr_span[slot, s, 3] = kind
                    tr_span[slot, s, 4] = evals
                tr_span_n[slot] = s + 1
        if same_order and n > 0:
            stats[S_REUSED_ORDERS] += 1

        # 5. Remember this row's order and decisions; retire finished edges.
        prev_n = n
        for k in range(n):
            prev_aet[k] = aet[k]
            prev_poly[k] = cur_poly[k]
            prev_valid[k] = cur_valid[k]
        m = 0
        for k in range(n):
            e = aet[k]
            if e_last[e] > row:
                aet[m] = e
                m += 1
        if m != n:
            prev_n = -1  # an edge retired: the next row's order cannot match
        n = m


@jit(parallel=True)
def scanline_fill(
    height, width, rows_per_band,
    e_first, e_last, e_num, e_den, e_step, e_poly, bucket,
    px_, py_, pz_, parea, z_min, z_max, out, stats, capacity,
):
    """All rows, in parallel bands; `stats` is (n_bands, N_STATS)."""
    n_bands = (height + rows_per_band - 1) // rows_per_band
    no_trace = np.full(height, -1, dtype=np.int64)
    for band in numba.prange(n_bands):
        lo = band * rows_per_band
        hi = min(lo + rows_per_band, height)
        tr_aet = np.empty((0, 0), dtype=np.int64)
        tr_span = np.empty((0, 0, 5), dtype=np.int64)
        tr_n = np.empty(0, dtype=np.int64)
        scan_band(
            lo, hi, width, e_first, e_last, e_num, e_den, e_step, e_poly, bucket,
            px_, py_, pz_, parea, z_min, z_max, out[lo:hi], stats[band], capacity,
            no_trace, tr_aet, tr_aet, tr_n, tr_span, tr_n,
        )
