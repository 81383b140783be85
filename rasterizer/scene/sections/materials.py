"""[materials.NAME]: reflection model, colours (or color with ka, kd, ks), shininess, opacity and
transparency, and the model-specific options; also the check of a reference to a material by name."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rasterizer.quoting import excerpt, safe_repr
from rasterizer.scene.checks import (
    INVALID,
    MISSING,
    Validator,
    as_row,
    describe,
    fmt_vec,
    is_number,
    to_float,
)
from rasterizer.scene.schema import DISTRIBUTIONS, REFLECTION_MODELS, SPECULAR_WEIGHTS, Material

MATERIAL_KEYS = (
    "model",
    "ambient",
    "diffuse",
    "specular",
    "shininess",
    "emission",
    "opacity",
    "kt",
    "transparency",
    "color",
    "ka",
    "kd",
    "ks",
    "two_sided",
    "specular_weight",
    "distribution",
    "roughness",
    "fresnel_f0",
    "diffuse_map",
    "texture_wrap",
    "texture_filter",
    "texture_scale",
    "texture_offset",
    "opacity_map",
    "alpha_cutoff",
    "specular_map",
    "shininess_map",
    "ambient_map",
    "normal_map",
    "bump_scale",
)

#: The surface maps a material may name (docs/scene-format.md, "Specular, shininess, ambient
#: and normal maps"), each an image file like `diffuse_map`.
SURFACE_MAP_KEYS = ("specular_map", "shininess_map", "ambient_map", "normal_map")

#: With `color` alone, ka and kd default so that color = [1, 1, 1] gives
#: exactly OpenGL's default material (ambient 0.2, diffuse 0.8).
DEFAULT_KA = 0.2
DEFAULT_KD = 0.8

#: Material names a message about an unknown one lists.
DEFINED_SHOWN = 10

_PHONG_FAMILY = ("phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized")


def check_materials(v: Validator, value: object) -> tuple[dict[str, Material], set[str]]:
    """The valid materials, and every name the file defines (valid or not).

    Objects are checked against the defined names so that one broken
    material does not also make every object using it an error.
    """
    if value is MISSING:
        return {}, set()
    path = ("materials",)
    t = v.table(value, path, None, what="a table of named materials ([materials.NAME])")
    if t is None:
        return {}, set()
    out: dict[str, Material] = {}
    names: set[str] = set()
    for name, spec in t.items():
        if not isinstance(name, str):
            v.err.add(path + (safe_repr(name),), f"expected a material name (a string), got {describe(name)}")
            continue
        names.add(name)
        material = _material(v, name, spec, path + (name,))
        if material is not INVALID:
            out[name] = material
    return out, names


def check_material_name(v: Validator, value: object, path: tuple, material_names: set[str]) -> Any:
    """A name defined under [materials], or 'default' (an object's `material` or `back_material`)."""
    name = v.string(value, path, "a material name")
    if name is not INVALID and name != "default" and name not in material_names:
        # Sorted once per run: a scene may name many materials and misname many.
        known = v.memo.get("material names")
        if known is None or known[0] is not material_names:
            known = v.memo["material names"] = (material_names, sorted(material_names))
        names = known[1]
        guess = v.suggest(name, names)
        hint = f"; did you mean {excerpt(guess)}?" if guess is not None else ""
        defined = ", ".join(excerpt(n) for n in names[:DEFINED_SHOWN]) or "none"
        if len(names) > DEFINED_SHOWN:
            defined += f" and {len(names) - DEFINED_SHOWN} more"
        v.err.add(
            path,
            f"expected a material defined under [materials] (defined: {defined}) or 'default', "
            f"got {excerpt(name)}{hint}",
        )
        return INVALID
    return name


def _material(v: Validator, name: str, value: object, path: tuple) -> Any:
    t = v.table(value, path, MATERIAL_KEYS)
    if t is None:
        return INVALID
    kw: dict[str, Any] = {}
    if "model" in t:
        kw["model"] = v.enum(t["model"], path + ("model",), REFLECTION_MODELS)
    for key in ("ambient", "diffuse", "specular", "emission", "color"):
        if key in t:
            kw[key] = v.vec3(t[key], path + (key,), nonneg=True)
    if "shininess" in t:
        kw["shininess"] = v.number(t["shininess"], path + ("shininess",), lo=0)
    if "opacity" in t:
        kw["opacity"] = v.number(t["opacity"], path + ("opacity",), lo=0, hi=1)
    _transparency(v, t, path, kw)
    _lighting(v, t, path, kw)
    _textures(v, t, path, kw)
    for key in ("ka", "kd", "ks"):
        if key in t:
            kw[key] = v.number(t[key], path + (key,), lo=0, hi=1)

    for k, term in (("ka", "ambient"), ("kd", "diffuse")):
        if k in t and term in t:
            v.err.add(
                path + (k,),
                f"expected either {k} (with color) or an explicit {term}, got both",
            )
            kw[k] = INVALID
        elif k in t and "color" not in t:
            v.err.add(path + (k,), f"expected a color for {k} to scale, got no color")
            kw[k] = INVALID
    if "color" in t and "ambient" in t and "diffuse" in t:
        v.err.add(
            path + ("color",),
            "expected color only where it sets ambient or diffuse, got explicit ambient and diffuse too",
        )
        kw["color"] = INVALID
    if any(x is INVALID for x in kw.values()):
        return INVALID

    color = kw.pop("color", None)
    ka = kw.pop("ka", DEFAULT_KA)
    kd = kw.pop("kd", DEFAULT_KD)
    ks = kw.pop("ks", None)
    if color is not None:
        if "ambient" not in kw:
            kw["ambient"] = tuple(ka * c for c in color)
        if "diffuse" not in kw:
            kw["diffuse"] = tuple(kd * c for c in color)
    if ks is not None:
        # ks scales the specular colour: white for dielectrics, the
        # given (tinted) colour for metals.
        tint = kw.get("specular", (1.0, 1.0, 1.0))
        kw["specular"] = tuple(ks * c for c in tint)
    return Material(name=name, **kw)


def _transparency(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """Seed 000's transmission coefficient kt (opacity = 1 - kt) and its
    non-linear transparency factor {min, max, power}."""
    if "kt" in t:
        kt = v.number(t["kt"], path + ("kt",), lo=0, hi=1)
        if "opacity" in t:
            v.err.add(path + ("kt",), "expected either kt or opacity, got both")
        elif kt is not INVALID:
            kw["opacity"] = 1.0 - kt
    if "transparency" in t:
        tp = path + ("transparency",)
        table = v.table(t["transparency"], tp, ("min", "max", "power"))
        if table is None:
            return
        lo = v.number(table.get("min", 0.0), tp + ("min",), lo=0, hi=1)
        hi = v.number(table.get("max", 1.0), tp + ("max",), lo=0, hi=1)
        power = v.number(table.get("power", 1.0), tp + ("power",), lo=0)
        if INVALID in (lo, hi, power):
            return
        if lo > hi:
            v.err.add(tp, f"expected min <= max, got min {lo} > max {hi}")
            return
        kw["transparency"] = (float(lo), float(hi), float(power))


def _textures(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """`diffuse_map`, `opacity_map` and the surface maps (image files, relative to the scene file, through the
    file gate and decoded now, so `check` reports a broken one) and the
    texture options `texture_wrap`, `texture_filter`, `texture_scale`,
    `texture_offset`, the cut-out threshold `alpha_cutoff` and the normal map's
    `bump_scale` (docs/scene-format.md, "Textures", "Cut-outs" and "Specular, shininess,
    ambient and normal maps")."""
    from rasterizer.scene.textures import FILTERS, WRAPS

    if "diffuse_map" in t:
        kw["diffuse_map"] = _texture_file(v, t["diffuse_map"], path + ("diffuse_map",))
    if "opacity_map" in t:
        kw["opacity_map"] = _texture_file(v, t["opacity_map"], path + ("opacity_map",))
    # The surface maps (shading.surface_maps): the same file gate and decode check.
    for key in SURFACE_MAP_KEYS:
        if key in t:
            kw[key] = _texture_file(v, t[key], path + (key,))
    if "bump_scale" in t:
        kw["bump_scale"] = v.number(t["bump_scale"], path + ("bump_scale",))
    if "alpha_cutoff" in t:
        cutoff = t["alpha_cutoff"]
        if not is_number(cutoff) or not 0.0 <= float(cutoff) <= 1.0:
            v.fail(path + ("alpha_cutoff",), "a number in [0, 1] (opacity below it is cut out)", cutoff)
        else:
            kw["alpha_cutoff"] = float(cutoff)
    if "texture_wrap" in t:
        kw["texture_wrap"] = v.enum(t["texture_wrap"], path + ("texture_wrap",), WRAPS)
    if "texture_filter" in t:
        kw["texture_filter"] = v.enum(t["texture_filter"], path + ("texture_filter",), FILTERS)
    for key, nonzero in (("texture_scale", True), ("texture_offset", False)):
        if key in t:
            kw[key] = _uv_pair(v, t[key], path + (key,), nonzero)


def _texture_file(v: Validator, value: object, path: tuple) -> Any:
    import os
    from pathlib import Path

    from rasterizer.scene.files import tree_root
    from rasterizer.scene.textures import TextureError, checked_texture

    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value:
        return v.fail(path, "a path to an image file (PNG or JPEG)", value)
    p = Path(value)
    full = p if v.base_dir is None or p.is_absolute() else v.base_dir / p
    try:
        return checked_texture(full, root=tree_root(v.base_dir), allow_outside=v.allow_outside,
                               shown=f"texture {excerpt(value)}")
    except TextureError as exc:
        v.err.add(path, f"texture {excerpt(value)}: {exc.reason}")
        return INVALID


def _uv_pair(v: Validator, value: object, path: tuple, nonzero: bool) -> Any:
    row = as_row(value)
    if row is None or len(row) != 2 or not all(is_number(x) for x in row):
        return v.fail(path, "[u, v], two numbers", value)
    pair = tuple(to_float(x) for x in row)
    import math

    if not all(math.isfinite(x) for x in pair) or (nonzero and 0.0 in pair):
        return v.fail(path, "[u, v], two finite numbers" + (", not zero" if nonzero else ""), value)
    return pair


def _lighting(v: Validator, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
    """`two_sided`, `specular_weight` (Phong family) and `distribution`,
    `roughness`, `fresnel_f0` (Cook-Torrance) of a material
    (docs/scene-format.md, "Lighting options"). A key its model does not use
    is an error, not silence."""
    if "two_sided" in t:
        kw["two_sided"] = v.boolean(t["two_sided"], path + ("two_sided",))
    if "specular_weight" in t:
        kw["specular_weight"] = v.enum(t["specular_weight"], path + ("specular_weight",), SPECULAR_WEIGHTS)
    if "distribution" in t:
        kw["distribution"] = v.enum(t["distribution"], path + ("distribution",), DISTRIBUTIONS)
    if "roughness" in t:
        kw["roughness"] = v.number(t["roughness"], path + ("roughness",), lo=0, hi=1, lo_open=True)
    if "fresnel_f0" in t:
        kw["fresnel_f0"] = _fresnel_f0(v, t["fresnel_f0"], path + ("fresnel_f0",))
    model = kw.get("model", Material(name="").model)
    if model is INVALID:
        return
    for key, models in (
        ("specular_weight", _PHONG_FAMILY),
        ("distribution", ("cook-torrance",)),
        ("roughness", ("cook-torrance",)),
        ("fresnel_f0", ("cook-torrance",)),
    ):
        if key in t and model not in models:
            wanted = " or ".join(repr(m) for m in models)
            v.err.add(path + (key,), f"only used with model = {wanted}; expected no {key}, got model = {model!r}")
            kw[key] = INVALID
    if model != "cook-torrance":
        return
    if "roughness" in t and "shininess" in t:
        v.err.add(
            path + ("roughness",),
            "expected either roughness or shininess (which sets the roughness when it is not given), got both",
        )
        kw["roughness"] = INVALID
    for key in ("specular", "ks"):
        if "fresnel_f0" in t and key in t:
            v.err.add(
                path + ("fresnel_f0",),
                f"expected either fresnel_f0 or {key} (which sets F0 when fresnel_f0 is not given), got both",
            )
            kw["fresnel_f0"] = INVALID


def _fresnel_f0(v: Validator, value: object, path: tuple) -> Any:
    """Schlick's F0: one number (grey) or a colour, each in [0, 1]."""
    what = "a number in [0, 1] or 3 numbers in [0, 1]"
    if is_number(value):
        x = v.number(value, path, lo=0, hi=1, what=what)
        return x if x is INVALID else (x, x, x)
    row = as_row(value)
    if row is None or len(row) != 3 or not all(is_number(x) for x in row):
        return v.fail(path, what, value)
    out = tuple(to_float(x) for x in row)
    if not all(0.0 <= x <= 1.0 for x in out):  # also false for nan
        return v.fail(path, what, value, got_text=fmt_vec(row))
    return out
