"""Float32 vs float64, measured per stage on the hard cases (the renderer is not changed).

    python -m tests.hard_cases.precision

The renderer decides coverage with exact int64 edge functions, depth in
float64 and shading in float64 (or float32 on request). This script replays
the catalogue's cases with each stage in lower precision (simulated for
coverage, stepping and depth; the renderer's own float32 shading for
shading) and counts what goes wrong, against the exact oracle or the
float64 result:

  coverage  snap32: coordinates and 1/256 snapping in float32, then exact
            edge functions; edge32: snapping and edge functions in float32;
            edge64: exact snapping, edge functions in float64 instead of
            int64. Wrong = pixels whose coverage differs from the oracle's
            (summed over the case's triangles).
  stepping  a scanline edge walked with a floating x += dx/dy per row from
            its exact start (float32, float64) instead of the renderer's
            exact integer numerators: rows whose crossing column is wrong.
  depth     exact coverage, window depth interpolated in float32 (vertex
            depths, edge values and the division) vs float64: pixels whose
            nearest triangle differs from the oracle's (for the translucent
            case: pixels whose front layer differs).
  shading   `shade_point` and the reflection-model leaves in the renderer's
            float32 shading (their `shading.float32` twins, on the NumPy
            path) against float64: max relative error, NaN/inf counts, and
            whether float32 flushes one of the case's inputs to 0 or inf.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np

from tests import exact_oracle as eo
from tests.hard_cases import catalogue as cat

P = 256


# -- coverage -----------------------------------------------------------------------


def _grid(window, dtype):
    c0, r0, w, h = window
    cols, rows = np.meshgrid(np.arange(c0, c0 + w), np.arange(r0, r0 + h))
    px = (cols * P + P // 2).astype(dtype)
    py = (rows * P + P // 2).astype(dtype)
    return px, py


def _float_coverage(xs, ys, window, dtype):
    """Coverage of one triangle given in (already snapped) fixed-point units of `dtype`,
    every operation in `dtype`: orientation, zero-area test, edge functions, fill rule."""
    xs = [dtype(v) for v in xs]
    ys = [dtype(v) for v in ys]
    area = (xs[1] - xs[0]) * (ys[2] - ys[0]) - (xs[2] - xs[0]) * (ys[1] - ys[0])
    px, py = _grid(window, dtype)
    if area == 0 or not np.isfinite(area):
        return np.zeros(px.shape, dtype=bool)
    if area < 0:
        xs = [xs[0], xs[2], xs[1]]
        ys = [ys[0], ys[2], ys[1]]
    inside = np.ones(px.shape, dtype=bool)
    for k in range(3):
        ax, ay, bx, by = xs[(k + 1) % 3], ys[(k + 1) % 3], xs[(k + 2) % 3], ys[(k + 2) % 3]
        dx, dy = bx - ax, by - ay
        e = dx * (py - ay) - dy * (px - ax)
        top_left = dy < 0 or (dy == 0 and dx > 0)
        inside &= (e > 0) | ((e == 0) & top_left)
    return inside


def _snap(values, dtype):
    v = np.asarray(values, dtype=dtype)
    return np.rint(v * dtype(P))


def coverage_errors(case):
    """Wrong pixels per simulated variant, summed over the case's triangles and windows."""
    d = case.data
    triangles = d["triangles"] if case.kind == "screen" else d["screen"]
    wins = d.get("windows") or [(0, 0, d.get("width", 16), d.get("height", 16))]
    if case.kind == "scene":
        wins = [(0, 0, d["scene"]["render"]["width"], d["scene"]["render"]["height"])]
    wrong = {"snap32": 0, "edge32": 0, "edge64": 0}
    for tri in triangles:
        xs = [float(v[0]) for v in tri]
        ys = [float(v[1]) for v in tri]
        exact_x = [eo.snap_fixed(v) for v in xs]
        exact_y = [eo.snap_fixed(v) for v in ys]
        for win in wins:
            c0, r0, w, h = win
            want = eo.coverage(tri, w, h, col0=c0, row0=r0)
            with np.errstate(all="ignore"):
                s32x, s32y = _snap(xs, np.float32), _snap(ys, np.float32)
                # snap32: float32 snapping, then the exact integer test (the oracle's)
                snapped = [(Fraction(int(a), P), Fraction(int(b), P)) for a, b in zip(s32x, s32y)]
                got = eo.coverage(snapped, w, h, col0=c0, row0=r0)
                wrong["snap32"] += int((got != want).sum())
                got = _float_coverage(s32x, s32y, win, np.float32)
                wrong["edge32"] += int((got != want).sum())
                got = _float_coverage(exact_x, exact_y, win, np.float64)
                wrong["edge64"] += int((got != want).sum())
    return wrong


def stepping_errors(case):
    """Rows where a float-stepped edge crossing lands in another column than the exact one."""
    d = case.data
    height = d.get("height", 16)
    wrong = {"step32": 0, "step64": 0}
    rows_total = 0
    for tri in d["triangles"]:
        v = [(eo.snap(x), eo.snap(y)) for x, y in tri]
        for k in range(3):
            (xa, ya), (xb, yb) = v[k], v[(k + 1) % 3]
            if ya == yb:
                continue
            if ya > yb:
                xa, ya, xb, yb = xb, yb, xa, ya
            j0 = max(math.ceil(ya - eo.HALF), 0)
            j1 = min(math.ceil(yb - eo.HALF) - 1, height - 1)
            if j1 < j0:
                continue
            slope = (xb - xa) / (yb - ya)
            rows = np.arange(j0, j1 + 1)
            x_exact = [xa + (Fraction(int(j)) + eo.HALF - ya) * slope for j in rows]
            c_exact = np.array([math.ceil(x - eo.HALF) for x in x_exact])
            rows_total += len(rows)
            for name, dtype in (("step32", np.float32), ("step64", np.float64)):
                inc = dtype(float(slope))
                x = np.empty(len(rows), dtype=dtype)
                acc = dtype(float(x_exact[0]))
                for i in range(len(rows)):
                    x[i] = acc
                    acc = dtype(acc + inc)
                c = np.ceil(x.astype(np.float64) - 0.5).astype(np.int64)
                wrong[name] += int((c != c_exact).sum())
    wrong["rows"] = rows_total
    return wrong


# -- depth ----------------------------------------------------------------------------


def _screen_of_case(case):
    """(x, y fixed (T, 3) int64, z (T, 3) float64, width, height) as the renderer sets them up."""
    if case.kind == "screen":
        from tests.hard_cases.runner import screen_of_pixels

        d = case.data
        s = screen_of_pixels(d["triangles"], d.get("depths"), d["width"], d["height"])
    else:
        import rasterizer as rz
        from rasterizer.pipeline import screen_triangles

        s = screen_triangles(rz.scene_from_dict(case.data["scene"]))
    return s


def _nearest(screen, dtype, window):
    """Nearest screen triangle per pixel with depth interpolated in `dtype` (coverage exact)."""
    c0, r0, w, h = window
    cols, rows = np.meshgrid(np.arange(c0, c0 + w), np.arange(r0, r0 + h))
    px = cols.astype(np.int64) * P + P // 2
    py = rows.astype(np.int64) * P + P // 2
    best = np.full(px.shape, np.inf, dtype=dtype)
    best_t = np.full(px.shape, -1, dtype=np.int64)
    for t in range(len(screen)):
        x, y, b = screen.x[t], screen.y[t], screen.bias[t]
        e = []
        for k in range(3):
            ax, ay, bx, by = x[(k + 1) % 3], y[(k + 1) % 3], x[(k + 2) % 3], y[(k + 2) % 3]
            e.append((bx - ax) * (py - ay) - (by - ay) * (px - ax))
        inside = (e[0] + b[0] >= 0) & (e[1] + b[1] >= 0) & (e[2] + b[2] >= 0)
        z = screen.z[t].astype(dtype)
        with np.errstate(all="ignore"):
            dep = (e[0].astype(dtype) * z[0] + e[1].astype(dtype) * z[1] + e[2].astype(dtype) * z[2]) / dtype(screen.area[t])
        nearer = inside & (dep < best)
        best = np.where(nearer, dep, best)
        best_t = np.where(nearer, t, best_t)
    return best_t


def depth_errors(case):
    """Pixels whose nearest triangle differs from the oracle's, with float32 and float64 depth."""

    s = _screen_of_case(case)
    wins = case.data.get("windows") or [(0, 0, s.width, s.height)]
    out = {"depth32": 0, "depth64": 0}
    for win in wins:
        c0, r0, w, h = win
        img = eo.rasterize([eo.from_fixed(s.x[t], s.y[t]) for t in range(len(s))], w, h,
                           [tuple(float(v) for v in s.z[t]) for t in range(len(s))], col0=c0, row0=r0)
        want = img.ids_array()
        for name, dtype in (("depth32", np.float32), ("depth64", np.float64)):
            out[name] += int((_nearest(s, dtype, win) != want).sum())
    return out


# -- shading ----------------------------------------------------------------------------


def _rel(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    scale = np.maximum(np.abs(b), 1e-30)
    with np.errstate(all="ignore"):
        r = np.abs(a - b) / scale
    return float(np.nanmax(np.where(np.isfinite(a), r, np.inf))) if r.size else 0.0


def _flushed(values) -> bool:
    """Whether float32 turns some non-zero input into 0 (or a finite one into inf)."""
    v = np.concatenate([np.asarray(x, dtype=np.float64).ravel() for x in values])
    with np.errstate(over="ignore"):
        v32 = v.astype(np.float32).astype(np.float64)
    return bool(((v != 0) & (v32 == 0)).any() or (np.isfinite(v) & ~np.isfinite(v32)).any())


def shading_errors(case):
    """Per model: (max relative error of the renderer's float32 shading vs
    its float64 shading, non-finite float32 values, whether float32 flushes
    an input to 0 or inf). float32 is `shading.float32`'s twin of the same
    code, on the NumPy path (the Numba twin gives the same values)."""
    from rasterizer.shading.float32 import float32_twin
    from rasterizer.jit import python_function
    from rasterizer.shading import models as md
    from rasterizer.shading.illumination import shade_point
    from tests.hard_cases.runner import shading_tables

    d = case.data
    rows = []
    if case.kind == "lobe":
        fn = getattr(md, d["function"])
        fn64, fn32 = python_function(fn), python_function(float32_twin(fn))
        calls = d["args"] if isinstance(d["args"], list) else [d["args"]]
        worst, bad = 0.0, 0
        for args in calls:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f64 = fn64(*[np.array([a], dtype=np.float64) for a in args])
                f32 = fn32(*[np.array([a], dtype=np.float32) for a in args])
            bad += int((~np.isfinite(np.asarray(f32, dtype=np.float64))).sum())
            worst = max(worst, _rel(f32, f64))
        rows.append((d["function"], worst, bad, _flushed([np.ravel(a) for a in calls])))
        return rows
    plain = {np.float64: python_function(shade_point), np.float32: python_function(float32_twin(shade_point))}
    for model in d["models"]:
        mats, lights = shading_tables(case, model)
        P_, N_ = np.asarray(d["points"], float), np.asarray(d["normals"], float)
        ga = d["ambient"]
        res = {}
        for dtype in (np.float64, np.float32):
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res[dtype] = np.stack(plain[dtype](*P_.astype(dtype).T, *N_.astype(dtype).T, mats.astype(dtype), 0,
                                                   lights.astype(dtype), dtype(ga), dtype(ga), dtype(ga)), axis=1)
        bad = int((~np.isfinite(res[np.float32].astype(np.float64))).sum())
        flushed = _flushed([P_, N_, lights])
        rows.append((model, _rel(res[np.float32], res[np.float64]), bad, flushed))
    return rows


# -- report -------------------------------------------------------------------------------


def measure():
    cov, step, depth, shade = [], [], [], []
    for c in cat.CASES:
        if c.kind == "screen" or (c.kind == "scene" and c.data.get("expect") == "oracle"):
            cov.append((c.name, coverage_errors(c)))
        if c.kind == "screen":
            s = stepping_errors(c)
            if s["rows"]:
                step.append((c.name, s))
        if (c.kind == "screen" and c.data.get("depths") is not None and c.area in ("depth", "scanline")) or (
            c.kind == "scene" and c.area in ("depth", "transparency") and c.data.get("expect") in ("nearest", "rgb")
            and c.name in ("near_far_ratio_1e6", "translucent_depths_2^-30_apart", "equal_depth_translucent_sheets")
        ):
            depth.append((c.name, depth_errors(c)))
        if c.kind in ("shade", "lobe"):
            shade.append((c.name, shading_errors(c)))
    return cov, step, depth, shade


def _fmt(x):
    if x == 0:
        return "0"
    if not math.isfinite(x):
        return "inf"
    return f"{x:.1e}"


def tables(results=None) -> str:
    cov, step, depth, shade = results or measure()
    out = []
    out.append("Coverage (wrong pixels vs the exact oracle; the renderer: int64, 0 everywhere)\n")
    out.append("| case | snap32 | edge32 | edge64 |")
    out.append("| --- | --- | --- | --- |")
    for name, w in cov:
        if any(w.values()):
            out.append(f"| `{name}` | {w['snap32']} | {w['edge32']} | {w['edge64']} |")
    clean = [name for name, w in cov if not any(w.values())]
    out.append(f"\n{len(clean)} of {len(cov)} coverage cases lose nothing in any variant.\n")
    out.append("Scanline stepping (rows with a wrong crossing column; the renderer: exact integers, 0)\n")
    out.append("| case | rows walked | step32 | step64 |")
    out.append("| --- | --- | --- | --- |")
    for name, s in step:
        if s["step32"] or s["step64"]:
            out.append(f"| `{name}` | {s['rows']} | {s['step32']} | {s['step64']} |")
    clean = [name for name, s in step if not (s["step32"] or s["step64"])]
    out.append(f"\n{len(clean)} of {len(step)} cases' edges step without error in both.\n")
    out.append("Depth (pixels whose nearest surface differs from the exact oracle's; the renderer: float64)\n")
    out.append("| case | depth32 | depth64 |")
    out.append("| --- | --- | --- |")
    for name, w in depth:
        if w["depth32"] or w["depth64"]:
            out.append(f"| `{name}` | {w['depth32']} | {w['depth64']} |")
    clean = [name for name, w in depth if not (w["depth32"] or w["depth64"])]
    out.append(f"\n{len(clean)} of {len(depth)} depth cases are decided like the oracle in both: "
               + ", ".join(f"`{n}`" for n in clean) + ".\n")
    out.append("Shading (the renderer's float32 shading, `shading_precision = \"float32\"`, vs its float64 shading:"
               " `shade_point` and the model leaves)\n")
    out.append("| case | model | max rel. error | non-finite | float32 flushes an input |")
    out.append("| --- | --- | --- | --- | --- |")
    total = same = 0
    for name, rows in shade:
        for model, err, bad, flushed in rows:
            total += 1
            if err == 0 and bad == 0:
                same += 1
                continue
            out.append(f"| `{name}` | {model} | {_fmt(err)} | {bad} | {'yes' if flushed else ''} |")
    out.append(f"\nThe other {same} of {total} (case, model) evaluations give float64's values exactly.")
    return "\n".join(out) + "\n"


SUMMARY = """\
Per stage, what the renderer uses and what breaks in float32 (the tables above):

- **Coverage: int64 fixed point, exact.** Snapped coordinates are integers of 1/256 pixel and the
  edge functions exact integer polynomials (products below 2^56 inside the guard band), so coverage
  equals the exact oracle on every case. Simulated in float32: snapping (`snap32`) is exact only
  while x * 256 < 2^24, i.e. below 65536 px, so it fails on the guard-band-scale case; float32 edge
  functions (`edge32`) are exact only while their products fit 24 bits, i.e. for edges spanning
  less than 16 px (2^12 units) each way. All the 12-16 px cases pass, but a 46-px edge whose exact
  edge value at a pixel centre is 1 loses it: that pixel is covered twice or not at all. Even
  float64 edge functions (`edge64`) fail once products pass 2^53, on the 2^20-px guard-band edge.
- **Scanline stepping: exact integer numerators.** Walking an edge with a floating
  `x += dx / dy` drifts (over the 8000-row edge: about 2e-4 px in float32, 2e-13 px in float64),
  and any drift flips an exact tie: both miss the tie at (9, 7994) at the far end, float64 also
  four earlier ties on that edge and two on the strip's diagonals.
- **Depth: float64.** float64 decides every depth case as the oracle does. float32 ties the
  2^-40 depth gap (every pixel goes to the farther, earlier triangle), the walls of the near/far
  ratio 1e6 case (window depths 1e-9 apart near 1) and the translucent sheets 2^-35 apart in window
  depth (the wrong front layer everywhere), and z-fights on exactly coplanar large triangles whose
  depth numerators need ~40 bits. The small cases (exact ties, interpenetration, cyclic overlap)
  survive float32 only because their numerators fit in 24 bits.
- **Shading: float64 by default, float32 on request** (`[render] shading_precision`,
  `shading.float32`). The leaves guard every division with floors such as `max(|v|, 1e-300)`; 1e-300
  and 5e-324 are 0 in float32, so the float32 twins take their own values (the smallest normal
  float32 as the floor, float32's smallest subnormal, and 2^-60 .. 2^60 as the range where `unit`
  squares directly): no case gives NaN or inf in float32 either (zero normals, the halfway vector
  of L = -V, a light at the surface, the point at the eye, Cook-Torrance at N.V = 0, Beckmann at
  N.H = 0). Where nothing is degenerate the error is float32 rounding (about 2e-8 relative, times
  the exponent in a specular lobe), except where it decides or cancels: the spot-cone test 1e-7 rad
  from the cutoff comes out on the wrong side (light where there is none), and GGX's
  1 + (a^2 - 1) near the mirror limit loses 2.6e-2 (float64: 6e-11). The 1e-200 inputs of three
  cases do not exist in float32: they flush to 0, so the tiny normal becomes a zero normal and the
  light 1e-200 away sits on the point.
"""


def markdown_section(results=None) -> str:
    return (
        "## Float32 vs float64\n\n"
        "The renderer's precision per stage: coverage int64 (exact), depth float64, shading float64\n"
        "(float32 on request). Measured with `python -m tests.hard_cases.precision` on the catalogue's\n"
        "cases: coverage, stepping and depth simulated in lower precision (the renderer is unchanged),\n"
        "shading in the renderer's own float32 shading.\n\n"
        + tables(results) + "\n" + SUMMARY
    )


def main() -> int:
    print(tables())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
