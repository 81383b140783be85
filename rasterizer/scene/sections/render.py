"""[render]: image size, visibility, shading, backend, lighting model options, and its `output` table
(the image pipeline: encoding, exposure, tone, range, dither, bits)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from rasterizer.conventions import MAX_IMAGE_SIDE
from rasterizer.scene.checks import INVALID, MISSING, Validator, describe, did_you_mean, fmt_num, one_of
from rasterizer.quoting import excerpt
from rasterizer.scene.schema import (
    BACKENDS,
    BITS,
    DITHERS,
    ENCODINGS,
    RANGES,
    SHADING_MODES,
    SHADING_PRECISIONS,
    SHADOW_MAP_MAX,
    SHADOW_MAP_MIN,
    SHADOW_PCF_MAX,
    TONES,
    VIEWERS,
    VISIBILITY_METHODS,
    OutputSettings,
    RenderSettings,
)

RENDER_KEYS = ("width", "height", "background", "visibility", "shading", "samples", "backend", "output", "layers", "coverage",
               "two_sided", "viewer", "shading_precision", "shadows", "shadow_map_size", "shadow_bias",
               "shadow_slope_bias", "shadow_pcf")
OUTPUT_KEYS = ("encoding", "gamma", "dither", "range", "exposure", "tone", "bits", "dither_seed")


def check_render(v: Validator, value: object) -> RenderSettings:
    """[render]; the defaults for a missing table, and for each key that is missing or wrong."""
    if value is MISSING:
        return RenderSettings()
    path = ("render",)
    t = v.table(value, path, RENDER_KEYS)
    if t is None:
        return RenderSettings()
    kw: dict[str, Any] = {}
    for key in ("width", "height"):
        if key in t:
            kw[key] = v.number(t[key], path + (key,), integer=True, lo=1, hi=MAX_IMAGE_SIDE)
    if "background" in t:
        kw["background"] = v.vec3(t["background"], path + ("background",), nonneg=True)
    for key, choices in (("visibility", VISIBILITY_METHODS), ("shading", SHADING_MODES), ("backend", BACKENDS),
                         ("shading_precision", SHADING_PRECISIONS)):
        if key in t:
            kw[key] = v.enum(t[key], path + (key,), choices)
    if "samples" in t:
        samples = v.number(t["samples"], path + ("samples",), integer=True, lo=1)
        if samples is not INVALID:
            # Supersampling renders a (width*s, height*s) image, which must
            # stay inside the guard band's safe size like any other.
            defaults = RenderSettings()
            sides = [kw.get(k, getattr(defaults, k)) for k in ("width", "height")]
            side = max([x for x in sides if x is not INVALID], default=1)
            if side * samples > MAX_IMAGE_SIDE:
                samples = v.fail(
                    path + ("samples",),
                    f"an integer >= 1 with max(width, height) * samples <= {MAX_IMAGE_SIDE}",
                    samples,
                    got_text=f"{fmt_num(samples)} ({side} * {fmt_num(samples)} = {fmt_num(side * samples)})",
                )
        kw["samples"] = samples
    if "output" in t:
        kw["output"] = _output(v, t["output"], path + ("output",))
    if "layers" in t:
        kw["layers"] = v.number(t["layers"], path + ("layers",), integer=True, lo=1, hi=256)
    if "coverage" in t:
        n = v.number(t["coverage"], path + ("coverage",), integer=True, lo=1, hi=8)
        if n is not INVALID and n not in (1, 2, 4, 8):
            n = v.fail(path + ("coverage",), "1, 2, 4 or 8 samples per axis", n)
        kw["coverage"] = n
    _lighting(v, t, path, kw)
    _shadows(v, t, path, kw)
    return RenderSettings(**{k: x for k, x in kw.items() if x is not INVALID})


def _lighting(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """`two_sided` and `viewer` (OpenGL's GL_LIGHT_MODEL_*; docs/scene-format.md, "Lighting options")."""
    if "two_sided" in t:
        kw["two_sided"] = v.boolean(t["two_sided"], path + ("two_sided",))
    if "viewer" in t:
        kw["viewer"] = v.enum(t["viewer"], path + ("viewer",), VIEWERS)


def _shadows(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """`shadows` and the shadow maps' size, bias and filter (docs/scene-format.md, "Shadows")."""
    if "shadows" in t:
        kw["shadows"] = v.boolean(t["shadows"], path + ("shadows",))
    if "shadow_map_size" in t:
        kw["shadow_map_size"] = v.number(t["shadow_map_size"], path + ("shadow_map_size",), integer=True,
                                         lo=SHADOW_MAP_MIN, hi=SHADOW_MAP_MAX)
    for key in ("shadow_bias", "shadow_slope_bias"):
        if key in t:
            kw[key] = v.number(t[key], path + (key,), lo=0, hi=1e6)
    if "shadow_pcf" in t:
        kw["shadow_pcf"] = v.number(t["shadow_pcf"], path + ("shadow_pcf",), integer=True, lo=0, hi=SHADOW_PCF_MAX)


def _output(v: Validator, value: object, path: tuple) -> Any:
    t = v.table(value, path, OUTPUT_KEYS)
    if t is None:
        return INVALID
    kw: dict[str, Any] = {}
    if "encoding" in t:
        kw["encoding"] = v.enum(t["encoding"], path + ("encoding",), ENCODINGS)
    if "range" in t:
        kw["range"] = v.enum(t["range"], path + ("range",), RANGES)
    if "dither" in t:
        kw["dither"] = _dither(v, t["dither"], path + ("dither",))
    _image_pipeline(v, t, path, kw)
    if "gamma" in t:
        kw["gamma"] = v.number(t["gamma"], path + ("gamma",), lo=0, lo_open=True)
        encoding = kw.get("encoding", OutputSettings().encoding)
        if encoding is not INVALID and encoding != "gamma":
            # A gamma that silently does nothing is worse than an error.
            v.err.add(
                path + ("gamma",),
                f"only used with encoding = 'gamma'; expected no gamma, got encoding = {encoding!r}",
            )
    return OutputSettings(**{k: x for k, x in kw.items() if x is not INVALID})


def _dither(v: Validator, value: object, path: tuple) -> Any:
    """`dither`: true (= 'ordered'), false, or a method name."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, str):
        if value in DITHERS:
            return str(value)
        guess = did_you_mean(value, DITHERS)
        hint = f"; did you mean {guess!r}?" if guess is not None else ""
        v.err.add(path, f"expected true, false or {one_of(DITHERS)}, got {excerpt(value)}{hint}")
        return INVALID
    v.err.add(path, f"expected true or false, got {describe(value)}; or a method, {one_of(DITHERS)}")
    return INVALID


def _image_pipeline(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """`exposure`, `tone`, `bits`, `dither_seed` of the output table (seed 000's image pipeline)."""
    if "exposure" in t:
        kw["exposure"] = v.number(t["exposure"], path + ("exposure",), lo=-64, hi=64)
    if "tone" in t:
        kw["tone"] = v.enum(t["tone"], path + ("tone",), TONES)
    if "bits" in t:
        bits = v.number(t["bits"], path + ("bits",), integer=True, what="8 or 16")
        if bits is not INVALID and bits not in BITS:
            bits = v.fail(path + ("bits",), "8 or 16", t["bits"])
        kw["bits"] = bits
    if "dither_seed" in t:
        kw["dither_seed"] = v.number(t["dither_seed"], path + ("dither_seed",), integer=True, lo=0)
        dither = kw.get("dither", OutputSettings().dither)
        if dither is not INVALID and dither != "noise":
            # Like gamma: a seed that silently does nothing is worse than an error.
            shown = fmt_num(dither) if isinstance(dither, bool) else repr(dither)
            v.err.add(
                path + ("dither_seed",),
                f"only used with dither = 'noise'; expected no dither_seed, got dither = {shown}",
            )
