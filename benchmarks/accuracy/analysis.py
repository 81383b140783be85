"""The accuracy study's analysis: reading the rows of `run_study`.

Picking a row, the Pareto front of error against time, and the prose
findings (`reading`) that the report prints under "Reading". Plain Python on
the row dicts: no rendering, no matplotlib.
"""

from __future__ import annotations

import math

from benchmarks.accuracy.study import COVERAGES, MODELS, PARETO_KNOBS, SAMPLES, SCENES, VISIBILITIES


def pick(rows, scene: str, knob: str, value, series: str = "") -> dict | None:
    for r in rows:
        if r["scene"] == scene and r["knob"] == knob and r["value"] == str(value) and r["series"] == series:
            return r
    return None


def pareto_points(rows, scene: str) -> list[dict]:
    """The rows of a scene that share its one reference, each setting once."""
    seen, out = set(), []
    for r in rows:
        if r["scene"] == scene and r["knob"] in PARETO_KNOBS and r["rmse"] > 0 and r["settings"] not in seen:
            seen.add(r["settings"])
            out.append(r)
    return out


def pareto_front(points: list[dict]) -> list[dict]:
    """The rows no other row beats in both time and RMSE, fastest first."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p["time_ms"], p["rmse"])):
        if p["rmse"] < best:
            front.append(p)
            best = p["rmse"]
    return front


def _pct(a: float, b: float) -> float:
    """How much more a is than b, in percent."""
    return 100.0 * (a / b - 1.0)


def _notch_ms(r: dict) -> float:
    """Half-width of the uncertainty of a row's median time: McGill's notch,
    1.57 IQR / sqrt(runs), roughly a 95% interval for the median. It narrows
    with more runs, where the spread itself (the IQR) does not."""
    return 1.57 * (r.get("time_iqr_ms") or 0.0) / math.sqrt(r.get("runs", 1))


def resolved(a: dict, b: dict) -> bool:
    """The two rows' median times differ by more than their uncertainties
    (their notches do not overlap): only then does the reading call one
    faster. Rows timed once have no noise estimate and are never resolved."""
    if a.get("runs", 1) < 2 or b.get("runs", 1) < 2:
        return False
    return abs(a["time_ms"] - b["time_ms"]) > _notch_ms(a) + _notch_ms(b)


def _costs(a: dict, b: dict) -> str:
    """How a's time compares with b's, "within noise" when it is."""
    if not resolved(a, b):
        return "takes the same time, within noise, as"
    d = _pct(a["time_ms"], b["time_ms"])
    return f"costs {d:.0f}% more time than" if d >= 0 else f"takes {-d:.0f}% less time than"


def _within_noise(a: dict, b: dict) -> str:
    return "" if resolved(a, b) else ", within noise"


def _removed(err: float, base_err: float) -> float:
    """Percent of base_err that err removes."""
    return 100.0 * (1.0 - err / base_err)


def reading(rows: list[dict], settings: dict) -> list[str]:
    """Short findings computed from the rows (one bullet each)."""
    out = []
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    for name in scenes:
        sc = SCENES.get(name)
        lv = sc.levels_quick if settings.get("quick") else sc.levels if sc else ()
        low = 2 if 2 in lv else (lv[1] if len(lv) > 1 else None)
        base = sc.base_level if sc else None
        for level in dict.fromkeys(x for x in (low, base) if x is not None):
            g, p, f = (pick(rows, name, "tessellation", level, m) for m in ("gouraud", "phong", "flat"))
            if g and p:
                out.append(
                    f"**{name}, {sc.level_name} {level}**: Phong shading {_costs(p, g)} "
                    f"Gouraud ({p['time_ms']:.1f} vs {g['time_ms']:.1f} ms) and removes "
                    f"{_removed(p['rmse'], g['rmse']):.0f}% of its RMSE ({g['rmse']:.4f} -> {p['rmse']:.4f}); "
                    + (f"flat shading's RMSE is {f['rmse']:.4f} at {f['time_ms']:.1f} ms (it {_costs(f, g)} "
                       f"Gouraud)." if f else ""))
        tess = sorted((r for r in rows if r["scene"] == name and r["knob"] == "tessellation" and r["series"] == "phong"),
                      key=lambda r: int(r["value"]))
        if len(tess) >= 2:
            best = min(r["rmse"] for r in tess)
            knee = next(r for r in tess if r["rmse"] <= 1.1 * best)
            fin = tess[-1]
            pack = fin.get("stages_ms", {}).get("pack")
            txt = (f"**{name}, tessellation** (Phong shading): RMSE falls from {tess[0]['rmse']:.4f} at level "
                   f"{tess[0]['value']} to {fin['rmse']:.4f} at level {fin['value']}; it is within 10% of its "
                   f"minimum from level {knee['value']} on ({knee['time_ms']:.1f} ms), while the finest level costs "
                   f"{fin['time_ms']:.1f} ms ({fin['time_ms'] / knee['time_ms']:.1f}x"
                   + (f", {pack:.1f} ms of it building and packing the mesh" if pack is not None else "") + ")")
            rc, s4 = pick(rows, name, "visibility", "raycast"), pick(rows, name, "supersampling", 4)
            if sc and sc.analytic and rc:
                txt += (f". The ray cast at one sample (exact geometry) has RMSE {rc['rmse']:.4f}: the floor that "
                        f"aliasing leaves, which no tessellation lowers")
            elif s4:
                txt += (f". What is left is mostly aliasing: 4x4 supersampling at the base level reaches "
                        f"{s4['rmse']:.4f}")
            out.append(txt + ".")
        ss = [pick(rows, name, "supersampling", s) for s in SAMPLES]
        cov = [pick(rows, name, "coverage", c) for c in COVERAGES]
        if ss[0] and ss[2]:
            s1, s4 = ss[0], ss[2]
            txt = (f"**{name}, anti-aliasing**: 4x4 supersampling removes {_removed(s4['rmse'], s1['rmse']):.0f}% of the "
                   f"RMSE of one sample per pixel ({s1['rmse']:.4f} -> {s4['rmse']:.4f}) for "
                   f"{s4['time_ms'] / s1['time_ms']:.1f}x the time")
            if ss[3]:
                txt += f"; 8x8 reaches {ss[3]['rmse']:.4f} at {ss[3]['time_ms'] / s1['time_ms']:.1f}x"
            if cov[0] and all(cov):
                c1 = cov[0]
                txt += (". A-buffer coverage masks (shaded once per fragment) take the A-buffer's one-sample RMSE "
                        f"{c1['rmse']:.4f} ({c1['time_ms']:.1f} ms) to " + ", ".join(
                            f"{r['rmse']:.4f} at {c}x{c} ({r['time_ms'] / c1['time_ms']:.1f}x its time)"
                            for c, r in zip(COVERAGES[1:], cov[1:])))
                best_cov = min(cov[1:], key=lambda r: r["rmse"])
                txt += f" (4x4 supersampling: {s4['rmse']:.4f} at {s4['time_ms']:.1f} ms)"
                if _removed(best_cov["rmse"], c1["rmse"]) < 0.5 * _removed(s4["rmse"], s1["rmse"]):
                    txt += (f": far less than supersampling removes (at {best_cov['value']}x{best_cov['value']}: PSNR "
                            f"{c1['psnr']:.1f} -> {best_cov['psnr']:.1f} dB, max error {c1['max_error']:.3f} -> "
                            f"{best_cov['max_error']:.3f}). The silhouettes are smoothed, but new errors appear where "
                            f"two surfaces lie close together (see the coverage error image). Each fragment is ordered by one depth (its pixel centre's, clamped to the "
                            f"triangle), so there a farther fragment can be composited over a nearer one on some "
                            f"samples -- a likely cause, not yet isolated")
                drops = [(c, r["dropped_fragments"]) for c, r in zip(COVERAGES, cov) if r.get("dropped_fragments")]
                if drops:
                    txt += ("; the 8-layer fragment lists overflowed, dropping " +
                            ", ".join(f"{d} fragments at {c}x{c}" for c, d in drops) + " (reported by the A-buffer)")
            out.append(txt + ".")
        vis = {v: pick(rows, name, "visibility", v) for v in VISIBILITIES}
        if all(vis.values()):
            z, s, a, rc = vis["zbuffer"], vis["scanline"], vis["abuffer"], vis["raycast"]
            same = "the same error" if abs(z["rmse"] - s["rmse"]) <= 1e-12 * max(z["rmse"], 1e-300) else \
                f"RMSE {s['rmse']:.5f} vs {z['rmse']:.5f}"
            txt = (f"**{name}, visibility**: scanline and z-buffer give {same} ({s['time_ms']:.1f} vs "
                   f"{z['time_ms']:.1f} ms{_within_noise(s, z)}); the A-buffer (one coverage sample) costs {a['time_ms']:.1f} ms for RMSE "
                   f"{a['rmse']:.4f}; the ray cast costs {rc['time_ms']:.1f} ms "
                   f"({rc['time_ms'] / z['time_ms']:.1f}x the z-buffer) for RMSE {rc['rmse']:.4f}")
            if sc and sc.analytic:
                txt += (" -- exact geometry and normals, so what it leaves is aliasing alone, against "
                        f"{z['rmse']:.4f} for the z-buffer at {sc.level_name} {sc.base_level}")
            else:
                txt += f" (brute-force triangles, timed once) -- the same tessellated surface as the z-buffer's"
            out.append(txt + ".")
        p64, p32 = pick(rows, name, "precision", "float64"), pick(rows, name, "precision", "float32")
        if p64 and p32:
            d = p32["rmse"] - p64["rmse"]
            txt = (f"**{name}, precision**: float32 shading changes the RMSE against the reference by {d:+.2e} "
                   f"({p64['rmse']:.6f} -> {p32['rmse']:.6f}) and the PSNR by {p32['psnr'] - p64['psnr']:+.3f} dB")
            if "vs_float64_max" in p32:
                txt += (f"; against the float64-shaded image its largest difference is {p32['vs_float64_max']:.1e} "
                        f"(relative {p32['vs_float64_rel']:.1e}), and {100 * p32['vs_float64_8bit']:.3f}% of pixels "
                        "change their 8-bit sRGB value (by one step)")
            txt += (f". It takes {p32['time_ms']:.1f} ms against {p64['time_ms']:.1f} ms here{_within_noise(p32, p64)} "
                    "(each setting timed on its own; docs/performance.md, \"Float32 shading\", times the two "
                    "alternating, at 1080p).")
            out.append(txt)
        mods = {m: pick(rows, name, "model", m) for m in MODELS}
        if all(mods.values()):
            fastest = min(mods.values(), key=lambda r: r["time_ms"])
            slowest = max(mods.values(), key=lambda r: r["time_ms"])
            worst = max(mods.values(), key=lambda r: r["rmse"])
            bestm = min(mods.values(), key=lambda r: r["rmse"])
            out.append(
                f"**{name}, reflection model** (each against its own reference): times range from "
                f"{fastest['time_ms']:.1f} ms ({fastest['value']}) to {slowest['time_ms']:.1f} ms ({slowest['value']})"
                f"{_within_noise(fastest, slowest)}; "
                f"RMSE from {bestm['rmse']:.4f} ({bestm['value']}) to {worst['rmse']:.4f} ({worst['value']}), PSNR "
                f"from {min(r['psnr'] for r in mods.values()):.1f} to {max(r['psnr'] for r in mods.values()):.1f} dB. "
                f"The error follows the look: brighter, sharper highlights (the normalized lobes exceed 1) weigh "
                f"heavily in the linear RMSE, while the 8-bit encoding behind the PSNR clips them.")
        nb, npy = pick(rows, name, "backend", "numba"), pick(rows, name, "backend", "numpy")
        if nb and npy:
            same = abs(nb["rmse"] - npy["rmse"]) <= 1e-9 * max(nb["rmse"], 1e-300)
            out.append(
                f"**{name}, backend**: NumPy takes {npy['time_ms']:.1f} ms, Numba {nb['time_ms']:.1f} ms "
                f"({npy['time_ms'] / nb['time_ms']:.1f}x faster), " +
                ("with the same error." if same else f"RMSE {npy['rmse']:.6f} vs {nb['rmse']:.6f}."))
        maps = [r for r in rows if r["scene"] == name and r["knob"] == "shadow_map"]
        off = next((r for r in maps if r["value"] == "off"), None)
        maps = sorted((r for r in maps if r["value"] != "off"), key=lambda r: int(r["value"]))
        if off and maps:
            best = min(maps, key=lambda r: r["rmse"])
            knee = next(r for r in maps if r["rmse"] <= off["rmse"] - 0.9 * (off["rmse"] - best["rmse"]))
            txt = (f"**{name}, shadows** (against the ray cast's shadow rays): leaving shadows out has RMSE "
                   f"{off['rmse']:.4f} ({off['time_ms']:.1f} ms); shadow maps of " + ", ".join(
                       f"{r['value']} ({r['rmse']:.4f}, {r['time_ms']:.1f} ms)" for r in maps)
                   + f" texels per side; {knee['value']} already removes 90% of what the finest removes")
            pcf = sorted((r for r in rows if r["scene"] == name and r["knob"] == "pcf"), key=lambda r: int(r["value"]))
            if len(pcf) > 1:
                bp = min(pcf, key=lambda r: r["rmse"])
                txt += (". Percentage-closer filtering at radius " + ", ".join(
                    f"{r['value']}: {r['rmse']:.4f} ({r['time_ms']:.1f} ms)" for r in pcf)
                        + f"; the lowest error at radius {bp['value']}" + (
                            " (the truth is a hard shadow whose edge only the reference's supersampling softens: a "
                            "small filter stands in for that, a wider one blurs the edge past it)"
                            if 0 < int(bp["value"]) < int(pcf[-1]["value"]) else ""))
            out.append(txt + ".")
        ref = pick(rows, name, "reference", "self")
        if ref:
            out.append(f"**{name}, the reference itself** renders again to error {ref['rmse']:.1e} in "
                       f"{ref['time_ms'] / 1e3:.1f} s (timed once): {ref['settings']}.")
        front = pareto_front(pareto_points(rows, name))
        if front:
            out.append(f"**{name}, Pareto front** (fastest first): " + "; ".join(
                f"{short_label(r)} ({r['time_ms']:.1f} ms, RMSE {r['rmse']:.4f})" for r in front) + ".")
    return out


def short_label(r: dict) -> str:
    """A row's setting in a few words, for the Pareto front in the reading and the plot."""
    if r.get("base"):
        return "base setting"
    if r["knob"] == "shading":
        return f"{r['value']} shading"
    if r["knob"] == "tessellation":
        return f"{r['series']} at level {r['value']}"
    if r["knob"] == "supersampling":
        return f"{r['value']}x{r['value']} samples"
    if r["knob"] == "coverage":
        return f"A-buffer coverage {r['value']}x{r['value']}"
    if r["knob"] == "shadow_map":
        return "no shadows" if r["value"] == "off" else f"shadow map {r['value']}^2"
    if r["knob"] == "pcf":
        return f"PCF radius {r['value']}"
    return f"{r['knob']} {r['value']}"
