"""The accuracy study's report: the files a run of `python -m benchmarks.accuracy` writes.

docs/accuracy.csv (`write_csv`), the Pareto plot and one plot per knob
(`plot`, matplotlib imported only there), the reference and error images
(`error_images`), and docs/accuracy.md (`write_report`: method, the reading
from `benchmarks.accuracy.analysis`, a table per knob and scene).
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np

from benchmarks.accuracy.analysis import pareto_front, pareto_points, reading, short_label
from benchmarks.accuracy.study import (
    CSV_COLUMNS, KNOBS, MAX_REPEATS, MIN_TIMED_S, PARETO_KNOBS, SCENES, SHADOW_BASE_MAP, SHADOW_BASE_MAP_QUICK, Config,
    Study, knob_settings,
)

#: Where the report goes by default (`--docs`).
DOCS = Path(__file__).resolve().parents[2] / "docs"


def _fmt(x, spec):
    if x is None:
        return ""
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, spec)


def write_csv(rows: list[dict], path: Path) -> None:
    import csv

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([r["knob"], r["value"], r["scene"], _fmt(r["time_ms"], ".3f"), _fmt(r["rmse"], ".6g"),
                        _fmt(r["max_error"], ".6g"), _fmt(r["psnr"], ".3f"), r["series"], _fmt(r["compile_ms"], ".1f"),
                        r["runs"], "" if r.get("dropped_fragments") is None else r["dropped_fragments"],
                        _fmt(r.get("time_spread"), ".3f"), _fmt(r.get("time_iqr_ms"), ".3f"), r["settings"]])


def write_png(path: Path, rgb_linear: np.ndarray) -> None:
    """The linear image as the renderer would save it (sRGB, clamped)."""
    from rasterizer.image.encode import to_display
    from rasterizer.image.png import encode_png
    from rasterizer.image.quantize import to_uint8
    from rasterizer.scene.schema import OutputSettings

    path.write_bytes(encode_png(to_uint8(to_display(rgb_linear, OutputSettings()))))


def write_error_png(path: Path, rgb: np.ndarray, reference: np.ndarray, gain: float = 10.0) -> None:
    """|rgb - reference| x gain per channel, linear, clipped to [0, 1], no gamma (black = exact)."""
    from rasterizer.image.png import encode_png

    e = np.clip(np.abs(rgb - reference) * gain, 0.0, 1.0)
    path.write_bytes(encode_png(np.round(e * 255.0).astype(np.uint8)))


KNOB_TITLES = {
    "shading": "shading mode", "tessellation": "tessellation level (one line per shading mode)",
    "supersampling": "supersampling per axis", "coverage": "A-buffer coverage samples per axis",
    "visibility": "visibility path", "precision": "shading precision", "model": "reflection model (own reference)",
    "backend": "backend", "shadow_map": "shadow map texels per side (own reference: ray-cast shadows)",
    "pcf": "PCF radius in texels (own reference: ray-cast shadows)",
    "area_samples": "area-light samples (own reference: ray cast, 256 samples, a shadow ray each)",
    "texture_filter": "texture filter (checker only: nearest, bilinear, trilinear mipmapping)",
}
MARKERS = {"shading": "o", "tessellation": ".", "supersampling": "s", "coverage": "D", "visibility": "^",
           "precision": "x", "backend": "v", "texture_filter": "P"}


def _log_axes(ax) -> None:
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    for axis, scale in ((ax.xaxis, ax.set_xscale), (ax.yaxis, ax.set_yscale)):
        scale("log")
        axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())


def plot(rows: list[dict], img_dir: Path, settings: dict) -> list[Path]:
    """The Pareto plot and one plot per knob (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img_dir.mkdir(parents=True, exist_ok=True)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    written = []

    fig, axes = plt.subplots(1, len(scenes), figsize=(6.2 * len(scenes), 4.8), squeeze=False)
    for ax, name in zip(axes[0], scenes):
        pts = pareto_points(rows, name)
        for knob in PARETO_KNOBS:
            ks = [r for r in pts if r["knob"] == knob]
            for series in dict.fromkeys(r["series"] for r in ks):
                ss = [r for r in ks if r["series"] == series]
                ax.scatter([r["time_ms"] for r in ss], [r["rmse"] for r in ss], marker=MARKERS[knob], s=28,
                           label=f"{knob} ({series})" if series else knob, alpha=0.75)
        front = pareto_front(pts)
        if front:
            xs, ys = [front[0]["time_ms"]], [front[0]["rmse"]]
            for p in front[1:]:
                xs += [p["time_ms"], p["time_ms"]]
                ys += [ys[-1], p["rmse"]]
            ax.plot(xs, ys, "k-", lw=1.2, label="Pareto front")
            for p in front:
                ax.annotate(short_label(p), (p["time_ms"], p["rmse"]), fontsize=6, xytext=(4, 3),
                            textcoords="offset points")
        _log_axes(ax)
        ax.set_xlabel("render time, ms (median, compile excluded)")
        ax.set_ylabel("RMSE vs reference (linear RGB)")
        ax.set_title(f"{name}: error vs time")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = img_dir / "accuracy_pareto.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    for knob in KNOB_TITLES:
        ks_all = [r for r in rows if r["knob"] == knob]
        if not ks_all:
            continue
        fig, axes = plt.subplots(1, len(scenes), figsize=(5.6 * len(scenes), 4.2), squeeze=False)
        for ax, name in zip(axes[0], scenes):
            ks = [r for r in ks_all if r["scene"] == name and r["rmse"] > 0]
            for series in dict.fromkeys(r["series"] for r in ks):
                ss = [r for r in ks if r["series"] == series]
                ordered = knob in ("tessellation", "supersampling", "coverage")  # lines join ordered sweeps only
                ax.plot([r["time_ms"] for r in ss], [r["rmse"] for r in ss], "-o" if ordered else "o", ms=4,
                        label=series or None)
                for r in ss:
                    ax.annotate(r["value"], (r["time_ms"], r["rmse"]), fontsize=7, xytext=(4, 3),
                                textcoords="offset points")
            _log_axes(ax)
            ax.set_xlabel("render time, ms")
            ax.set_ylabel("RMSE vs reference")
            ax.set_title(f"{name}: {KNOB_TITLES[knob]}", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            if any(r["series"] for r in ks):
                ax.legend(fontsize=8)
        fig.tight_layout()
        path = img_dir / f"accuracy_{knob}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def error_images(study: Study, img_dir: Path) -> list[tuple[str, Path]]:
    """Reference images and a few |error| x 10 images: Gouraud vs Phong at a
    low tessellation, one sample vs 4x4 supersampling."""
    img_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for (name, model), ref in study.references.items():
        if model in ("blinn-phong", "blinn-phong+shadows"):
            p = img_dir / f"accuracy_reference_{name}{'_shadows' if model.endswith('+shadows') else ''}.png"
            write_png(p, ref)
            out.append((f"{name}: reference" + (" with ray-cast shadows" if model.endswith("+shadows") else ""), p))
    quick = study.settings.get("quick")
    for name in dict.fromkeys(k[0] for k in study.images):
        sc = SCENES[name]
        ref = study.references.get((name, "blinn-phong"))
        shadowed = study.references.get((name, "blinn-phong+shadows"))
        for title, key, fname in (
            (f"shadow map {SHADOW_BASE_MAP}, vs ray-cast shadows", (name, "shadow_map", str(SHADOW_BASE_MAP), ""),
             f"shadow_map{SHADOW_BASE_MAP}"),
            ("shadow map, PCF 2, vs ray-cast shadows", (name, "pcf", "2", ""), "pcf2"),
        ):
            if key in study.images and shadowed is not None:
                p = img_dir / f"accuracy_error_{name}_{fname}.png"
                write_error_png(p, study.images[key], shadowed)
                out.append((f"{name}: {title}", p))
        lv = sc.levels_quick if quick else sc.levels
        low = 2 if 2 in lv else lv[0]
        for title, key, fname in (
            (f"Gouraud, level {low}", (name, "tessellation", str(low), "gouraud"), f"gouraud_level{low}"),
            (f"Phong, level {low}", (name, "tessellation", str(low), "phong"), f"phong_level{low}"),
            ("1 sample", (name, "supersampling", "1", ""), "samples1"),
            ("4x4 samples", (name, "supersampling", "4", ""), "samples4"),
            ("A-buffer coverage 4x4", (name, "coverage", "4", ""), "coverage4"),
        ):
            if key in study.images and ref is not None:
                p = img_dir / f"accuracy_error_{name}_{fname}.png"
                write_error_png(p, study.images[key], ref)
                out.append((f"{name}: {title}", p))
    return out


def table(rows: list[dict], scene: str, knob: str) -> str:
    from benchmarks.common import markdown_table

    ks = [r for r in rows if r["scene"] == scene and r["knob"] == knob]
    has_series = any(r["series"] for r in ks)
    header = (["shading"] if has_series else []) + [knob if knob != "tessellation" else "level", "time ms",
                                                    "RMSE", "max error", "PSNR dB"]
    body = []
    for r in ks:
        body.append(([r["series"]] if has_series else []) + [
            r["value"], f"{r['time_ms']:.1f}" + ("" if r["runs"] > 1 else " (1 run)"), f"{r['rmse']:.5f}",
            f"{r['max_error']:.4f}", "inf" if math.isinf(r["psnr"]) else f"{r['psnr']:.2f}"])
    return markdown_table(header, body)


def _runs_text(rows: list[dict]) -> str:
    runs = [r["runs"] for r in rows if r.get("runs", 1) > 1]
    return f"{min(runs)} to {max(runs)} runs per setting" if runs else "one run per setting"


def _threads_text(threads: dict | None) -> str:
    import numba

    n = numba.get_num_threads()
    txt = f"the study ran on {n} Numba thread{'s' if n > 1 else ''} (`--threads`)"
    if threads and len(threads) > 1:
        (one, t1), (many, tn) = sorted(threads.items())[0], sorted(threads.items())[-1]
        txt += (f". Measured side by side before the study (spheres base setting): {t1:.1f} ms on 1 thread, "
                f"{tn:.1f} ms on {many}. This machine's cores are shared with other work and a parallel region "
                f"waits for its slowest thread, so times on all threads depend on that other work (during "
                f"development the same setting took several times longer on 2 threads than on 1); one thread "
                f"measures the work itself")
    return txt + "."


def write_report(path: Path, rows: list[dict], study: Study, command: str, elapsed: float,
                 plots: list[Path], images: list[tuple[str, Path]], threads: dict | None = None) -> None:
    from benchmarks.common import machine_line

    st = study.settings
    w, h = st["size"]
    rel = lambda p: p.relative_to(path.parent).as_posix()  # noqa: E731
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    compiles = [r for r in rows if r.get("compile_ms") is not None]
    slowest_compile = max(compiles, key=lambda r: r["compile_ms"]) if compiles else None
    spreads = [r["time_spread"] for r in rows if r.get("runs", 1) > 1 and "time_spread" in r]
    swept_samples = ", ".join(v for v, _, _ in knob_settings(SCENES["spheres"], "supersampling", Config(), st["quick"]))
    lines = [
        "# Accuracy versus time",
        "",
        "What does accuracy cost? Every knob of the renderer is swept on its own, the others fixed, and each",
        "setting is placed by its render time and its error against a ground-truth image.",
        "",
        f"Measured by `{command}` on {machine_line()}, at {w}x{h} pixels; the study took "
        f"{elapsed / 60:.1f} minutes ({elapsed:.0f} s) of wall time"
        + (" (`--quick`: smaller images, fewer levels, a smaller reference -- a smoke run; the full study is "
           "`python -m benchmarks.accuracy`)." if st["quick"] else "."),
        "This file, `docs/accuracy.csv` and `docs/img/accuracy_*.png` are generated by that command; edit",
        "`benchmarks/accuracy/`, not them.",
        "",
        "## Method",
        "",
        "- **Scenes** (built as dicts in `benchmarks/accuracy/study.py`): "
        + "; ".join(f"*{n}*: {SCENES[n].description}" for n in scenes if n in SCENES) + ".",
        f"- **Ground truth.** For *spheres* (analytic shapes only): the ray-cast path (`visibility=\"raycast\"`: "
        f"exact spheres and plane, exact normals, float64), supersampled {st['ref_samples']}x{st['ref_samples']} "
        "per pixel. For *teapot* (a mesh): the teapot at level "
        f"{SCENES['teapot'].ref_level_quick if st['quick'] else SCENES['teapot'].ref_level}, Phong-shaded, z-buffer, "
        f"{st['ref_samples']}x{st['ref_samples']} samples. The reflection-model rows are each measured against a "
        "reference rendered with that same model. The shadow rows (*spheres* only) are measured against the ray "
        "cast with shadow rays (`visibility.raycast.light_reaches`: one exact ray per shaded point and light), "
        "the same supersampling.",
        "- **Base setting** (what stays fixed while one knob moves): Phong shading, sphere subdivisions "
        f"{SCENES['spheres'].base_level} / teapot level {SCENES['teapot'].base_level}, 1 sample per pixel, "
        "z-buffer, Numba backend, the scene's Blinn-Phong material, float64.",
        f"- **Time**: `result.stats[\"time\"][\"render\"]` (the sum of the pipeline's stages, from packing the "
        f"scene -- which builds the meshes, so finer tessellation pays for its mesh -- to the box filter), the "
        f"median of at least {st['repeats']} runs after one warm-up run"
        + ("" if st["quick"] else f", and of more (up to {MAX_REPEATS}) until {MIN_TIMED_S:g} s of timed runs "
                                  "have run") + f" ({_runs_text(rows)}). The settings of one knob are timed "
        "together, interleaved (one run of each in turn), so a slow drift of the shared machine falls on all the "
        "settings a reading compares, not on whichever ran at the time. The Numba compile (or cache load) of the first "
        "call is excluded and reported apart (`compile_ms` in the CSV; kernels compile or load from the cache "
        "once per process, so only the first setting to use a kernel shows it"
        + (f": at most {slowest_compile['compile_ms']:.0f} ms, for {slowest_compile['scene']} "
           f"{slowest_compile['knob']} = {slowest_compile['value']}" if slowest_compile else "") + "). Rows marked "
        "\"(1 run)\" were timed once: ray casting a mesh (every triangle against every ray) and the reference."
        + (f" **Noise**: a setting's run-to-run spread is the interquartile range of its timed runs "
           f"(`time_iqr_ms` in the CSV; over the median, `time_spread`): {100 * statistics.median(spreads):.1f}% "
           f"at the median over the settings, {100 * max(spreads):.1f}% at most. The reading calls two "
           f"settings' times different only where their medians differ by more than the medians' "
           f"uncertainties (McGill's notches, 1.57 IQR / sqrt(runs) each, roughly 95% intervals: the notched "
           f"box plot's test), and says \"within noise\" where they do not." if spreads else ""),
        "- **Threads**: " + _threads_text(threads),
        "- **Error** (`rasterizer.image.compare.image_errors`): RMSE and maximum absolute error of linear RGB "
        "against the reference, and PSNR of the two images' 8-bit sRGB encodings. The maximum error is "
        "nearly always an edge pixel, so it moves little until edges are anti-aliased.",
        "- **Precision**: `[render] shading_precision`: float64 (the default) or float32 lighting "
        "(`rasterizer/shading/float32.py`); geometry, coverage and depth stay int64 / float64, so only colours "
        "change.",
        "- **Knobs**: shading (flat, Gouraud, Phong); tessellation (sphere subdivisions / teapot level, swept "
        "for each shading mode); supersampling " + swept_samples + " per axis (box filter); A-buffer coverage masks 1, 2, "
        "4, 8 per axis (`visibility=\"abuffer\"`: edge coverage only, one shade per fragment); visibility "
        "(scanline, z-buffer, A-buffer, ray cast); precision; reflection model (Phong, Blinn-Phong, their "
        "normalized forms, Cook-Torrance with the same colours and shininess); backend (Numba, NumPy); "
        "hard shadows (`[render] shadows = true`; the point light casts them through a cube map of six "
        "views): shadow map size per side (`shadow_map`, \"off\" is the base render without shadows, against "
        "the shadowed truth) and percentage-closer filter radius (`pcf`, at the default 1024 map; "
        f"{SHADOW_BASE_MAP_QUICK} with `--quick`).",
        "",
        "## Error against time",
        "",
        f"![Pareto plot]({rel(path.parent / 'img' / 'accuracy_pareto.png')})",
        "",
        "Every setting of every knob except the reflection model (whose rows have their own references); the",
        "black steps join the Pareto front: the settings no other setting beats in both time and error.",
        "",
        "## Reading",
        "",
    ]
    lines += [f"- {t}" for t in reading(rows, st)]
    lines += ["", "## Tables and plots per knob", ""]
    for knob in KNOBS:
        if not any(r["knob"] == knob for r in rows):
            continue
        lines += [f"### {knob}", ""]
        img = path.parent / "img" / f"accuracy_{knob}.png"
        if img in plots:
            lines += [f"![{knob}]({rel(img)})", ""]
        for name in scenes:
            if any(r["scene"] == name and r["knob"] == knob for r in rows):
                lines += [f"*{name}*", "", table(rows, name, knob), ""]
    if images:
        lines += ["## Images", "",
                  "The reference (sRGB), then absolute errors against it per channel, x10, in linear RGB without "
                  "gamma (black = exact, white = 0.1 or more):", ""]
        for name in scenes:
            mine = [(t.split(": ", 1)[1], p) for t, p in images if t.startswith(name + ": ")]
            if mine:
                lines += [f"*{name}*", "", "| " + " | ".join(t for t, _ in mine) + " |", "|" + "---|" * len(mine),
                          "| " + " | ".join(f"![{name} {t}]({rel(p)})" for t, p in mine) + " |", ""]
    lines += [
        "## Place your own settings on the chart",
        "",
        "`rasterizer render SCENE --reference REF.png|.npy|.pfm` prints the RMSE, max error and PSNR of a render",
        "against a reference (measured as here) and its render time (one run, compile excluded). To compare",
        "with the study's own references, export the scenes and their references (full size), then render",
        "with your settings:",
        "",
        "```sh",
        "python -m benchmarks.accuracy --export /tmp/accuracy   # spheres.toml, teapot.toml, *-reference.npy",
        "# the spheres are objects[1..3]; the base setting has subdivisions 4, 1 sample, Phong shading",
        "rasterizer render /tmp/accuracy/spheres.toml -o /tmp/mine.png --shading gouraud --samples 2 \\",
        "    -D 'objects[1].subdivisions=5' -D 'objects[2].subdivisions=5' -D 'objects[3].subdivisions=5' \\",
        "    --reference /tmp/accuracy/spheres-reference.npy",
        "rasterizer render /tmp/accuracy/teapot.toml -o /tmp/mine.png -D 'objects[0].level=12' \\",
        "    --reference /tmp/accuracy/teapot-reference.npy",
        "```",
        "",
        "It prints `reference REF: RMSE r, max error m, PSNR p dB, render t s`:",
        "read RMSE and time against the plot above (`--export --quick` writes the smaller quick-mode images;",
        "prefix `NUMBA_NUM_THREADS=1` to time on one thread, as the study does).",
        "",
        "For a scene of your own, make the reference with the ray cast (analytic spheres, cubes and planes) or",
        "the finest tessellation, supersampled: `rasterizer render my.toml -o ref.npy --visibility raycast",
        "--samples 8`.",
        "",
    ]
    path.write_text("\n".join(lines))
