"""Scene validation: a plain dict (from TOML or Python) in, a checked `Scene` out.

Every problem is collected before anything is raised, so one run reports the
whole list. Each line reads `source: key.path: expected ..., got ...`; unknown
keys and enum values carry a "did you mean". Nothing here trusts the input's
types: a string where a table belongs, None, NumPy arrays, nested lists all
end in a `SceneError`, never in another exception.

NumPy arrays are accepted wherever a list of numbers is, so notebooks can pass
large meshes without building Python lists. Booleans are never numbers, even
though Python says `True == 1`: `width = true` is a mistake, not a 1.
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Sequence

import numpy as np

from rasterizer.conventions import MAX_IMAGE_SIDE
from rasterizer.scene.errors import ErrorCollector
from rasterizer.scene.schema import (
    BACKENDS,
    ENCODINGS,
    LIGHT_TYPES,
    PRIMITIVES,
    PROJECTIONS,
    RANGES,
    REFLECTION_MODELS,
    SHADING_MODES,
    SHADING_PRECISIONS,
    VISIBILITY_METHODS,
    Camera,
    Light,
    Material,
    MeshSpec,
    OutputSettings,
    RenderSettings,
    Scene,
    SceneObject,
    Transform,
)

__all__ = [
    "scene_from_dict",
    "PRIMITIVE_PARAMETERS",
    "TOP_LEVEL_KEYS",
    "RENDER_KEYS",
    "OUTPUT_KEYS",
    "CAMERA_KEYS",
    "AMBIENT_KEYS",
    "LIGHT_KEYS",
    "MATERIAL_KEYS",
    "OBJECT_KEYS",
    "INLINE_MESH_KEYS",
    "TRANSFORM_KEYS",
    "FOG_KEYS",
]

#: Light types of other renderers that this one cannot simulate, with why:
#: a scene naming one renders without it and warns.
UNSUPPORTED_LIGHT_TYPES = {
    "area": "they need soft shadows and integration over the emitter",
    "hemisphere": "sky/ground ambient is not modelled; use [ambient]",
    "environment": "image-based lighting is not modelled",
}

TOP_LEVEL_KEYS = ("render", "camera", "ambient", "lights", "materials", "objects", "fog")
RENDER_KEYS = ("width", "height", "background", "visibility", "shading", "samples", "backend", "output", "layers", "coverage",
               "two_sided", "viewer", "shading_precision")
#: [fog] (seed 000 depth cueing, OpenGL fog); docs/scene-format.md "Lighting options".
FOG_KEYS = ("mode", "front", "back", "density", "color", "apply")
OUTPUT_KEYS = ("encoding", "gamma", "dither", "range", "exposure", "tone", "bits", "dither_seed")
CAMERA_KEYS = ("projection", "position", "look_at", "up", "fov", "height", "near", "far")
AMBIENT_KEYS = ("color",)
LIGHT_KEYS = (
    "type",
    "position",
    "direction",
    "color",
    "ambient",
    "diffuse",
    "specular",
    "intensity",
    "attenuation",
    "cutoff",
    "exponent",
    "inner_cutoff",
)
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
)
OBJECT_KEYS = ("mesh", "file", "material", "transform", "cull", "name", "back_material")
INLINE_MESH_KEYS = ("positions", "faces", "normals")
TRANSFORM_KEYS = ("translate", "rotate", "scale", "matrix")

#: With `color` alone, ka and kd default so that color = [1, 1, 1] gives
#: exactly OpenGL's default material (ambient 0.2, diffuse 0.8).
DEFAULT_KA = 0.2
DEFAULT_KD = 0.8

#: Bad rows reported per array before the rest are summarised; a broken
#: 100k-vertex mesh should not print 100k lines.
MAX_ROW_ERRORS = 5


@dataclass(frozen=True)
class _Param:
    default: float | int
    integer: bool
    lo: float | int | None = None
    hi: float | int | None = None
    lo_open: bool = False


#: Parameters of each primitive (MeshSpec docstring): default and range.
PRIMITIVE_PARAMETERS: Mapping[str, Mapping[str, _Param]] = MappingProxyType(
    {
        "sphere": MappingProxyType(
            {"subdivisions": _Param(3, True, 0, 8), "radius": _Param(1.0, False, 0, None, lo_open=True)}
        ),
        "uv-sphere": MappingProxyType(
            {
                "segments": _Param(32, True, 3),
                "rings": _Param(16, True, 2),
                "radius": _Param(1.0, False, 0, None, lo_open=True),
            }
        ),
        "cube": MappingProxyType({"size": _Param(1.0, False, 0, None, lo_open=True)}),
        "plane": MappingProxyType(
            {"size": _Param(1.0, False, 0, None, lo_open=True), "divisions": _Param(1, True, 1)}
        ),
        "teapot": MappingProxyType({"level": _Param(8, True, 1, 64)}),
    }
)
_ALL_PRIMITIVE_PARAMS = tuple(sorted({p for params in PRIMITIVE_PARAMETERS.values() for p in params}))


class _Invalid:
    """Returned by a checker whose value was wrong (the error is already recorded)."""

    def __repr__(self) -> str:
        return "INVALID"


INVALID: Any = _Invalid()
_MISSING: Any = object()


# ---------------------------------------------------------------------------
# Describing values for "got ..." and classifying them


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _is_int(v: object) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _to_float(v: object) -> float:
    try:
        return float(v)  # type: ignore[arg-type]
    except OverflowError:
        # Only Python ints beyond float range get here; their sign survives.
        return math.inf if v > 0 else -math.inf  # type: ignore[operator]


def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fmt_num(x: object) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if _is_int(x):
        try:
            return _short(str(int(x)))  # type: ignore[arg-type]
        except ValueError:  # beyond Python's int-to-str digit limit
            return f"an integer of {int(x).bit_length()} bits"  # type: ignore[arg-type]
    return repr(_to_float(x))


def _fmt_bound(x: float | int) -> str:
    """Bounds in expectations print like a person writes them: 0, 180, 0.5."""
    f = float(x)
    return str(int(f)) if f.is_integer() else repr(f)


def _fmt_vec(values: Sequence[Any]) -> str:
    return "[" + ", ".join(_fmt_num(v) for v in values) + "]"


def describe(v: object) -> str:
    """A value as it appears after "got": short, and naming its type when that is the problem."""
    if v is None:
        return "None"
    if isinstance(v, (bool, np.bool_)):
        return f"a boolean ({'true' if v else 'false'})"
    if _is_number(v):
        return _fmt_num(v)
    if isinstance(v, str):
        return f"the string {_short(repr(v))}"
    if isinstance(v, Mapping):
        return "a table"
    if isinstance(v, np.ndarray):
        if v.ndim == 1 and v.size <= 8 and v.dtype.kind in "iuf":
            return _fmt_vec(v.tolist())
        return f"an array of shape {v.shape} and dtype {v.dtype}"
    if isinstance(v, (list, tuple)):
        if len(v) <= 8 and all(_is_number(x) or isinstance(x, (bool, np.bool_)) for x in v):
            return _fmt_vec(v)
        try:
            text = repr(v)
        except Exception:  # a pathological element; the length still helps
            text = ""
        if text and len(text) <= 60:
            return text
        return f"a list of {len(v)} items"
    return f"a {type(v).__name__}"


def _did_you_mean(word: object, candidates: Sequence[str]) -> str | None:
    if not isinstance(word, str) or not candidates:
        return None
    lowered = {c.lower(): c for c in candidates}
    if word.lower() in lowered:
        return lowered[word.lower()]
    matches = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[matches[0]] if matches else None


def _one_of(choices: Sequence[str]) -> str:
    return "one of " + ", ".join(repr(c) for c in choices)


def _unit(v: np.ndarray) -> np.ndarray:
    """v / |v| for any finite nonzero v, even when |v|**2 would under- or overflow."""
    v = v / np.abs(v).max()
    return v / np.linalg.norm(v)


def _as_row(v: object) -> list | None:
    """A 1-D sequence as a Python list, or None when it is not one."""
    if isinstance(v, (list, tuple)):
        return list(v)
    if isinstance(v, np.ndarray) and v.ndim == 1:
        return v.tolist()
    return None


# ---------------------------------------------------------------------------


class _Validator:
    def __init__(self, source: str, base_dir: Path | None):
        self.err = ErrorCollector(source)
        self.base_dir = base_dir
        self.obj_import = None  # obj_scene.ObjImport, made by the first `file` object
        self.warnings: list[str] = []  # effects the scene asks for that render differently

    # -- leaf checkers -----------------------------------------------------

    def fail(self, path: tuple, expected: str, got: object, *, got_text: str | None = None) -> Any:
        self.err.add(path, f"expected {expected}, got {got_text if got_text is not None else describe(got)}")
        return INVALID

    def number(
        self,
        v: object,
        path: tuple,
        *,
        lo: float | int | None = None,
        hi: float | int | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
        integer: bool = False,
        what: str | None = None,
    ) -> Any:
        if what is None:
            what = "an integer" if integer else "a number"
            if lo is not None and hi is not None:
                what += f" in {'(' if lo_open else '['}{_fmt_bound(lo)}, {_fmt_bound(hi)}{')' if hi_open else ']'}"
            elif lo is not None:
                what += f" {'>' if lo_open else '>='} {_fmt_bound(lo)}"
            elif hi is not None:
                what += f" {'<' if hi_open else '<='} {_fmt_bound(hi)}"
        if integer:
            if not _is_int(v):
                return self.fail(path, what, v)
            x: float | int = int(v)  # type: ignore[arg-type]
        else:
            if not _is_number(v):
                return self.fail(path, what, v)
            x = _to_float(v)
            if not math.isfinite(x):
                return self.fail(path, what, v)
        if lo is not None and (x < lo or (lo_open and x == lo)):
            return self.fail(path, what, v)
        if hi is not None and (x > hi or (hi_open and x == hi)):
            return self.fail(path, what, v)
        return x

    def vec3(self, v: object, path: tuple, *, nonneg: bool = False, nonzero: bool = False) -> Any:
        what = "3 numbers >= 0" if nonneg else "3 numbers"
        row = _as_row(v)
        if row is None:
            return self.fail(path, what, v)
        if len(row) != 3:
            if all(_is_number(x) for x in row):
                return self.fail(path, what, v, got_text=str(len(row)))
            return self.fail(path, what, v)
        if not all(_is_number(x) for x in row):
            return self.fail(path, what, v)
        out = tuple(_to_float(x) for x in row)
        if not all(math.isfinite(x) for x in out) or (nonneg and any(x < 0 for x in out)):
            return self.fail(path, what, v, got_text=_fmt_vec(row))
        if nonzero and not any(out):
            return self.fail(path, "a nonzero vector", v, got_text=_fmt_vec(row))
        return out

    def enum(self, v: object, path: tuple, choices: Sequence[str]) -> Any:
        if isinstance(v, str) and v in choices:
            return v
        guess = _did_you_mean(v, choices)
        hint = f"; did you mean {guess!r}?" if guess is not None else ""
        got = repr(v) if isinstance(v, str) else describe(v)
        self.err.add(path, f"expected {_one_of(choices)}, got {got}{hint}")
        return INVALID

    def boolean(self, v: object, path: tuple) -> Any:
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        return self.fail(path, "true or false", v)

    def string(self, v: object, path: tuple, what: str = "a string") -> Any:
        if isinstance(v, str):
            return v
        return self.fail(path, what, v)

    def unknown_key(self, path: tuple, candidates: Sequence[str], extra: str | None = None) -> None:
        key = path[-1]
        if not isinstance(key, str):
            # Only Python dicts have non-string keys; an int would print like a list index.
            path = path[:-1] + (repr(key),)
        guess = _did_you_mean(key, candidates)
        if guess is not None:
            self.err.add(path, f"unknown key; did you mean {guess!r}?")
        elif extra is not None:
            self.err.add(path, f"unknown key; {extra}")
        else:
            self.err.add(path, f"unknown key; expected {_one_of(candidates)}")

    def table(self, v: object, path: tuple, keys: Sequence[str] | None, what: str = "a table") -> Mapping | None:
        """The table itself, after reporting every key not in `keys` (None: any key)."""
        if not isinstance(v, Mapping):
            self.fail(path, what, v)
            return None
        if keys is not None:
            for key in v:
                if key not in keys:
                    self.unknown_key(path + (key,), keys)
        return v

    # -- sections ----------------------------------------------------------

    def scene(self, d: object) -> Scene | None:
        if not isinstance(d, Mapping):
            self.fail((), "a table of scene sections at the top level", d)
            return None
        for key in d:
            if key not in TOP_LEVEL_KEYS:
                self.unknown_key((key,), TOP_LEVEL_KEYS)
        kw: dict[str, Any] = {}
        render = self.render(d.get("render", _MISSING))
        kw["render"] = render
        kw["camera"] = self.camera(d.get("camera", _MISSING))
        ambient = self.ambient(d.get("ambient", _MISSING))
        if ambient is not INVALID:
            kw["ambient"] = ambient
        kw["lights"] = self.lights(d.get("lights", _MISSING))
        materials, names = self.materials(d.get("materials", _MISSING))
        kw["materials"] = MappingProxyType(materials)
        kw["objects"] = self.objects(d.get("objects", _MISSING), names)
        kw["fog"] = self.fog(d.get("fog", _MISSING))
        scene = Scene(**kw, source=self.err.source, base_dir=self.base_dir, warnings=tuple(self.warnings))
        # OBJ/MTL import: add the materials and warnings `file` objects brought.
        return scene if self.obj_import is None else self.obj_import.finish(scene)

    def material_transparency(self, t: dict, path: tuple, kw: dict) -> None:
        """Seed 000's transmission coefficient kt (opacity = 1 - kt) and its
        non-linear transparency factor {min, max, power}."""
        if "kt" in t:
            kt = self.number(t["kt"], path + ("kt",), lo=0, hi=1)
            if "opacity" in t:
                self.err.add(path + ("kt",), "expected either kt or opacity, got both")
            elif kt is not INVALID:
                kw["opacity"] = 1.0 - kt
        if "transparency" in t:
            tp = path + ("transparency",)
            table = self.table(t["transparency"], tp, ("min", "max", "power"))
            if table is None:
                return
            lo = self.number(table.get("min", 0.0), tp + ("min",), lo=0, hi=1)
            hi = self.number(table.get("max", 1.0), tp + ("max",), lo=0, hi=1)
            power = self.number(table.get("power", 1.0), tp + ("power",), lo=0)
            if INVALID in (lo, hi, power):
                return
            if lo > hi:
                self.err.add(tp, f"expected min <= max, got min {lo} > max {hi}")
                return
            kw["transparency"] = (float(lo), float(hi), float(power))

    # -- lighting options (docs/scene-format.md, "Lighting options") -------

    def render_lighting(self, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
        """`two_sided` and `viewer` of [render] (OpenGL's GL_LIGHT_MODEL_*)."""
        from rasterizer.scene.schema import VIEWERS

        if "two_sided" in t:
            kw["two_sided"] = self.boolean(t["two_sided"], path + ("two_sided",))
        if "viewer" in t:
            kw["viewer"] = self.enum(t["viewer"], path + ("viewer",), VIEWERS)

    def material_lighting(self, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
        """`two_sided`, `specular_weight` (Phong family) and `distribution`,
        `roughness`, `fresnel_f0` (Cook-Torrance) of a material. A key its
        model does not use is an error, not silence."""
        from rasterizer.scene.schema import DISTRIBUTIONS, SPECULAR_WEIGHTS

        if "two_sided" in t:
            kw["two_sided"] = self.boolean(t["two_sided"], path + ("two_sided",))
        if "specular_weight" in t:
            kw["specular_weight"] = self.enum(t["specular_weight"], path + ("specular_weight",), SPECULAR_WEIGHTS)
        if "distribution" in t:
            kw["distribution"] = self.enum(t["distribution"], path + ("distribution",), DISTRIBUTIONS)
        if "roughness" in t:
            kw["roughness"] = self.number(t["roughness"], path + ("roughness",), lo=0, hi=1, lo_open=True)
        if "fresnel_f0" in t:
            kw["fresnel_f0"] = self.fresnel_f0(t["fresnel_f0"], path + ("fresnel_f0",))
        model = kw.get("model", Material(name="").model)
        if model is INVALID:
            return
        phong_family = ("phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized")
        for key, models in (
            ("specular_weight", phong_family),
            ("distribution", ("cook-torrance",)),
            ("roughness", ("cook-torrance",)),
            ("fresnel_f0", ("cook-torrance",)),
        ):
            if key in t and model not in models:
                wanted = " or ".join(repr(m) for m in models)
                self.err.add(path + (key,), f"only used with model = {wanted}; expected no {key}, got model = {model!r}")
                kw[key] = INVALID
        if model != "cook-torrance":
            return
        if "roughness" in t and "shininess" in t:
            self.err.add(
                path + ("roughness",),
                "expected either roughness or shininess (which sets the roughness when it is not given), got both",
            )
            kw["roughness"] = INVALID
        for key in ("specular", "ks"):
            if "fresnel_f0" in t and key in t:
                self.err.add(
                    path + ("fresnel_f0",),
                    f"expected either fresnel_f0 or {key} (which sets F0 when fresnel_f0 is not given), got both",
                )
                kw["fresnel_f0"] = INVALID

    def fresnel_f0(self, v: object, path: tuple) -> Any:
        """Schlick's F0: one number (grey) or a colour, each in [0, 1]."""
        what = "a number in [0, 1] or 3 numbers in [0, 1]"
        if _is_number(v):
            x = self.number(v, path, lo=0, hi=1, what=what)
            return x if x is INVALID else (x, x, x)
        row = _as_row(v)
        if row is None or len(row) != 3 or not all(_is_number(x) for x in row):
            return self.fail(path, what, v)
        out = tuple(_to_float(x) for x in row)
        if not all(0.0 <= x <= 1.0 for x in out):  # also false for nan
            return self.fail(path, what, v, got_text=_fmt_vec(row))
        return out

    def material_name(self, v: object, path: tuple, material_names: set[str]) -> Any:
        """A name defined under [materials], or 'default' (e.g. `back_material`)."""
        name = self.string(v, path, "a material name")
        if name is not INVALID and name != "default" and name not in material_names:
            guess = _did_you_mean(name, sorted(material_names))
            hint = f"; did you mean {guess!r}?" if guess is not None else ""
            defined = ", ".join(repr(n) for n in sorted(material_names)) or "none"
            self.err.add(
                path,
                f"expected a material defined under [materials] (defined: {defined}) or 'default', got {name!r}{hint}",
            )
            return INVALID
        return name

    def fog(self, v: object) -> Any:
        """[fog]: seed 000's depth cueing and OpenGL's fog (schema.Fog). None when absent."""
        from rasterizer.scene.schema import FOG_APPLY, FOG_MODES, Fog

        if v is _MISSING:
            return None
        path = ("fog",)
        if not isinstance(v, Mapping):
            self.fail(path, "a table such as {mode = 'linear', front = 5, back = 20, color = [0.5, 0.5, 0.5]}", v)
            return None
        opengl_names = {"start": "front", "end": "back"}  # GL_FOG_START, GL_FOG_END
        for key in v:
            if key in FOG_KEYS:
                continue
            if key in opengl_names:
                self.err.add(path + (key,), f"unknown key; did you mean {opengl_names[key]!r}? (OpenGL's GL_FOG_{key.upper()})")
            else:
                self.unknown_key(path + (key,), FOG_KEYS)
        t = v
        defaults = Fog()
        kw: dict[str, Any] = {}
        if "mode" in t:
            kw["mode"] = self.enum(t["mode"], path + ("mode",), FOG_MODES)
        for key in ("front", "back"):
            if key in t:
                kw[key] = self.number(t[key], path + (key,))
        if "density" in t:
            kw["density"] = self.number(t["density"], path + ("density",), lo=0)
        if "color" in t:
            kw["color"] = self.vec3(t["color"], path + ("color",), nonneg=True)
        if "apply" in t:
            kw["apply"] = self.enum(t["apply"], path + ("apply",), FOG_APPLY)
        mode = kw.get("mode", defaults.mode)
        apply = kw.get("apply", defaults.apply)
        if mode is not INVALID:
            if mode == "linear":
                front, back = kw.get("front", defaults.front), kw.get("back", defaults.back)
                if front is not INVALID and back is not INVALID and not front < back:
                    if "back" in t or "front" not in t:
                        kw["back"] = self.fail(path + ("back",), f"a number > front ({_fmt_num(front)})", t.get("back", back))
                    else:
                        kw["front"] = self.fail(path + ("front",), f"a number < back ({_fmt_num(back)})", t["front"])
                if "density" in t:
                    self.err.add(path + ("density",), "only used with mode = 'exp' or 'exp2'; expected no density, got mode = 'linear'")
                    kw["density"] = INVALID
            else:
                for key in ("front", "back"):
                    if key in t:
                        self.err.add(path + (key,), f"only used with mode = 'linear'; expected no {key}, got mode = {mode!r}")
                        kw[key] = INVALID
        if apply == "cue" and "color" in t:
            # Depth cueing scales the lit terms; a fog colour it never uses is a mistake.
            self.err.add(path + ("color",), "only used with apply = 'blend'; expected no color, got apply = 'cue'")
            kw["color"] = INVALID
        if any(x is INVALID for x in kw.values()):
            return None
        return Fog(**kw)

    def render(self, v: object) -> RenderSettings:
        if v is _MISSING:
            return RenderSettings()
        path = ("render",)
        t = self.table(v, path, RENDER_KEYS)
        if t is None:
            return RenderSettings()
        kw: dict[str, Any] = {}
        for key in ("width", "height"):
            if key in t:
                kw[key] = self.number(t[key], path + (key,), integer=True, lo=1, hi=MAX_IMAGE_SIDE)
        if "background" in t:
            kw["background"] = self.vec3(t["background"], path + ("background",), nonneg=True)
        for key, choices in (("visibility", VISIBILITY_METHODS), ("shading", SHADING_MODES), ("backend", BACKENDS),
                             ("shading_precision", SHADING_PRECISIONS)):
            if key in t:
                kw[key] = self.enum(t[key], path + (key,), choices)
        if "samples" in t:
            samples = self.number(t["samples"], path + ("samples",), integer=True, lo=1)
            if samples is not INVALID:
                # Supersampling renders a (width*s, height*s) image, which must
                # stay inside the guard band's safe size like any other.
                defaults = RenderSettings()
                sides = [kw.get(k, getattr(defaults, k)) for k in ("width", "height")]
                side = max([x for x in sides if x is not INVALID], default=1)
                if side * samples > MAX_IMAGE_SIDE:
                    samples = self.fail(
                        path + ("samples",),
                        f"an integer >= 1 with max(width, height) * samples <= {MAX_IMAGE_SIDE}",
                        samples,
                        got_text=f"{samples} ({side} * {samples} = {side * samples})",
                    )
            kw["samples"] = samples
        if "output" in t:
            kw["output"] = self.output(t["output"], path + ("output",))
        if "layers" in t:
            kw["layers"] = self.number(t["layers"], path + ("layers",), integer=True, lo=1, hi=256)
        if "coverage" in t:
            n = self.number(t["coverage"], path + ("coverage",), integer=True, lo=1, hi=8)
            if n is not INVALID and n not in (1, 2, 4, 8):
                n = self.fail(path + ("coverage",), "1, 2, 4 or 8 samples per axis", n)
            kw["coverage"] = n
        self.render_lighting(t, path, kw)
        return RenderSettings(**{k: x for k, x in kw.items() if x is not INVALID})

    def output(self, v: object, path: tuple) -> Any:
        t = self.table(v, path, OUTPUT_KEYS)
        if t is None:
            return INVALID
        kw: dict[str, Any] = {}
        if "encoding" in t:
            kw["encoding"] = self.enum(t["encoding"], path + ("encoding",), ENCODINGS)
        if "range" in t:
            kw["range"] = self.enum(t["range"], path + ("range",), RANGES)
        if "dither" in t:
            kw["dither"] = self.dither(t["dither"], path + ("dither",))
        self.output_image_pipeline(t, path, kw)
        if "gamma" in t:
            kw["gamma"] = self.number(t["gamma"], path + ("gamma",), lo=0, lo_open=True)
            encoding = kw.get("encoding", OutputSettings().encoding)
            if encoding is not INVALID and encoding != "gamma":
                # A gamma that silently does nothing is worse than an error.
                self.err.add(
                    path + ("gamma",),
                    f"only used with encoding = 'gamma'; expected no gamma, got encoding = {encoding!r}",
                )
        return OutputSettings(**{k: x for k, x in kw.items() if x is not INVALID})

    def dither(self, v: object, path: tuple) -> Any:
        """`dither`: true (= 'ordered'), false, or a method name."""
        from rasterizer.scene.schema import DITHERS

        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, str):
            if v in DITHERS:
                return str(v)
            guess = _did_you_mean(v, DITHERS)
            hint = f"; did you mean {guess!r}?" if guess is not None else ""
            self.err.add(path, f"expected true, false or {_one_of(DITHERS)}, got {v!r}{hint}")
            return INVALID
        self.err.add(path, f"expected true or false, got {describe(v)}; or a method, {_one_of(DITHERS)}")
        return INVALID

    def output_image_pipeline(self, t: Mapping, path: tuple, kw: dict[str, Any]) -> None:
        """`exposure`, `tone`, `bits`, `dither_seed` of [render].output (seed 000's image pipeline)."""
        from rasterizer.scene.schema import BITS, TONES

        if "exposure" in t:
            kw["exposure"] = self.number(t["exposure"], path + ("exposure",), lo=-64, hi=64)
        if "tone" in t:
            kw["tone"] = self.enum(t["tone"], path + ("tone",), TONES)
        if "bits" in t:
            bits = self.number(t["bits"], path + ("bits",), integer=True, what="8 or 16")
            if bits is not INVALID and bits not in BITS:
                bits = self.fail(path + ("bits",), "8 or 16", t["bits"])
            kw["bits"] = bits
        if "dither_seed" in t:
            kw["dither_seed"] = self.number(t["dither_seed"], path + ("dither_seed",), integer=True, lo=0)
            dither = kw.get("dither", OutputSettings().dither)
            if dither is not INVALID and dither != "noise":
                # Like gamma: a seed that silently does nothing is worse than an error.
                shown = _fmt_num(dither) if isinstance(dither, bool) else repr(dither)
                self.err.add(
                    path + ("dither_seed",),
                    f"only used with dither = 'noise'; expected no dither_seed, got dither = {shown}",
                )

    def camera(self, v: object) -> Camera:
        if v is _MISSING:
            return Camera()
        path = ("camera",)
        t = self.table(v, path, CAMERA_KEYS)
        if t is None:
            return Camera()
        kw: dict[str, Any] = {}
        if "projection" in t:
            kw["projection"] = self.enum(t["projection"], path + ("projection",), PROJECTIONS)
        for key in ("position", "look_at"):
            if key in t:
                kw[key] = self.vec3(t[key], path + (key,))
        if "up" in t:
            kw["up"] = self.vec3(t["up"], path + ("up",), nonzero=True)
        if "fov" in t:
            kw["fov"] = self.number(t["fov"], path + ("fov",), lo=0, hi=180, lo_open=True, hi_open=True)
        if "height" in t:
            kw["height"] = self.number(t["height"], path + ("height",), lo=0, lo_open=True)
        for key in ("near", "far"):
            if key in t:
                kw[key] = self.number(t[key], path + (key,))

        defaults = Camera()
        val = {k: kw.get(k, getattr(defaults, k)) for k in CAMERA_KEYS}
        perspective = val["projection"] == "perspective"
        near, far = val["near"], val["far"]
        if perspective and near is not INVALID and near <= 0:
            kw["near"] = near = self.fail(
                path + ("near",), "a number > 0 for a perspective camera", t.get("near", near)
            )
        if near is not INVALID and far is not INVALID and not near < far:
            raw_near, raw_far = t.get("near", near), t.get("far", far)
            if "far" in t or "near" not in t:
                self.fail(path + ("far",), f"a number > near ({_fmt_num(raw_near)})", raw_far)
            else:
                self.fail(path + ("near",), f"a number < far ({_fmt_num(raw_far)})", raw_near)
            kw.pop("far", None)
        pos, at, up = val["position"], val["look_at"], val["up"]
        if pos is not INVALID and at is not INVALID:
            with np.errstate(all="ignore"):  # overflow is reported below, not warned about
                view = np.subtract(at, pos)
            if not np.isfinite(view).all():
                self.fail(path + ("look_at",), "a point within float range of camera.position",
                          val["look_at"], got_text=_fmt_vec(val["look_at"]))
            elif not view.any():
                key = "look_at" if "look_at" in t or "position" not in t else "position"
                other = "position" if key == "look_at" else "look_at"
                self.fail(
                    path + (key,),
                    f"a point different from camera.{other} {describe(t.get(other, val[other]))}",
                    t.get(key, val[key]),
                )
            elif up is not INVALID:
                cross = np.cross(_unit(view), _unit(np.asarray(up)))
                if np.linalg.norm(cross) < 1e-9:
                    key = "up" if "up" in t else "look_at" if "look_at" in t else "position"
                    self.fail(
                        path + (key,),
                        "camera.up not parallel to the view direction "
                        f"(look_at - position = {_fmt_vec(view.tolist())})",
                        val[key],
                        got_text=f"up = {describe(t.get('up', up))}",
                    )
        return Camera(**{k: x for k, x in kw.items() if x is not INVALID})

    def ambient(self, v: object) -> Any:
        if v is _MISSING:
            return INVALID
        path = ("ambient",)
        t = self.table(v, path, AMBIENT_KEYS, what="a table such as {color = [0.2, 0.2, 0.2]}")
        if t is None or "color" not in t:
            return INVALID
        return self.vec3(t["color"], path + ("color",), nonneg=True)

    def array_of_tables(self, v: object, path: tuple, example: str) -> list:
        if v is _MISSING:
            return []
        if not isinstance(v, (list, tuple)):
            self.fail(path, f"an array of tables ({example})", v)
            return []
        return list(v)

    def lights(self, v: object) -> tuple[Light, ...]:
        out = []
        for i, item in enumerate(self.array_of_tables(v, ("lights",), "[[lights]]")):
            kind = item.get("type") if isinstance(item, Mapping) else None
            if isinstance(kind, str) and kind in UNSUPPORTED_LIGHT_TYPES:
                # A light the renderer knows of but cannot do: rendered without
                # it, and said so (never silently dropped).
                self.warnings.append(
                    f"{self.err.source}: lights[{i}]: {kind} lights are not supported "
                    f"({UNSUPPORTED_LIGHT_TYPES[kind]}); the light is left out"
                )
                continue
            light = self.light(item, ("lights", i))
            if light is not INVALID:
                out.append(light)
        return tuple(out)

    def light(self, v: object, path: tuple) -> Any:
        t = self.table(v, path, LIGHT_KEYS)
        if t is None:
            return INVALID
        if "type" in t:
            kind = self.enum(t["type"], path + ("type",), LIGHT_TYPES)
        else:
            self.err.add(path + ("type",), f"missing; expected {_one_of(LIGHT_TYPES)}")
            kind = INVALID
        kw: dict[str, Any] = {}
        if "position" in t:
            kw["position"] = self.vec3(t["position"], path + ("position",))
        if "direction" in t:
            direction = self.vec3(t["direction"], path + ("direction",), nonzero=True)
            if direction is not INVALID:
                norm = math.hypot(*direction)  # hypot neither overflows nor underflows
                direction = tuple(x / norm for x in direction)
            kw["direction"] = direction
        colours = {}
        for key in ("color", "ambient", "diffuse", "specular"):
            if key in t:
                colours[key] = self.vec3(t[key], path + (key,), nonneg=True)
        intensity = 1.0
        if "intensity" in t:
            intensity = self.number(t["intensity"], path + ("intensity",), lo=0)
        if "attenuation" in t:
            att = self.vec3(t["attenuation"], path + ("attenuation",), nonneg=True)
            if att is not INVALID and not any(att):
                att = self.fail(
                    path + ("attenuation",), "3 numbers >= 0, not all zero", att, got_text=_fmt_vec(att)
                )
            kw["attenuation"] = att
        if "cutoff" in t:
            cutoff = self.number(t["cutoff"], path + ("cutoff",), what="a number in [0, 90] or 180")
            if cutoff is not INVALID and not (0 <= cutoff <= 90 or cutoff == 180):
                cutoff = self.fail(path + ("cutoff",), "a number in [0, 90] or 180", t["cutoff"])
            kw["cutoff"] = cutoff
        if "exponent" in t:
            kw["exponent"] = self.number(t["exponent"], path + ("exponent",), lo=0, hi=128)
        if "inner_cutoff" in t:
            inner = self.number(t["inner_cutoff"], path + ("inner_cutoff",), lo=0, hi=90)
            outer = kw.get("cutoff", 180.0)
            if inner is not INVALID and outer is not INVALID and not inner < outer <= 90:
                inner = self.fail(path + ("inner_cutoff",), "an angle below the cutoff (which must be <= 90)",
                                  t["inner_cutoff"])
            kw["inner_cutoff"] = inner

        if kind is not INVALID:
            needs = {"point": ("position",), "directional": ("direction",), "spot": ("position", "direction")}[kind]
            for key in ("position", "direction"):
                if key in needs and key not in t:
                    self.err.add(path + (key,), f"missing; a {kind} light needs a {key}")
                elif key not in needs and key in t:
                    self.err.add(path + (key,), f"a {kind} light has no {key}; expected it only on " + (
                        "point and spot lights" if key == "position" else "directional and spot lights"))
            for key in ("cutoff", "exponent", "inner_cutoff"):
                if key in t and kind != "spot":
                    self.err.add(path + (key,), f"only spot lights have a {key}; this is a {kind} light")
            if "attenuation" in t and kind == "directional":
                self.err.add(path + ("attenuation",), "a directional light is not attenuated (it has no position)")

        if kind is INVALID or any(x is INVALID for x in kw.values()) or intensity is INVALID:
            return INVALID
        if any(x is INVALID for x in colours.values()):
            return INVALID
        base = colours.get("color")
        diffuse = colours.get("diffuse", base if base is not None else (1.0, 1.0, 1.0))
        specular = colours.get("specular", base if base is not None else (1.0, 1.0, 1.0))
        ambient = colours.get("ambient", (0.0, 0.0, 0.0))
        scaled = [tuple(intensity * x for x in c) for c in (ambient, diffuse, specular)]
        if not all(math.isfinite(x) for c in scaled for x in c):
            return self.fail(path + ("intensity",), "a number whose product with the colours is finite",
                             t.get("intensity"))
        return Light(type=kind, ambient=scaled[0], diffuse=scaled[1], specular=scaled[2], **kw)

    def materials(self, v: object) -> tuple[dict[str, Material], set[str]]:
        """The valid materials, and every name the file defines (valid or not).

        Objects are checked against the defined names so that one broken
        material does not also make every object using it an error.
        """
        if v is _MISSING:
            return {}, set()
        path = ("materials",)
        t = self.table(v, path, None, what="a table of named materials ([materials.NAME])")
        if t is None:
            return {}, set()
        out: dict[str, Material] = {}
        names: set[str] = set()
        for name, spec in t.items():
            if not isinstance(name, str):
                self.err.add(path + (repr(name),), f"expected a material name (a string), got {describe(name)}")
                continue
            names.add(name)
            material = self.material(name, spec, path + (name,))
            if material is not INVALID:
                out[name] = material
        return out, names

    def material(self, name: str, v: object, path: tuple) -> Any:
        t = self.table(v, path, MATERIAL_KEYS)
        if t is None:
            return INVALID
        kw: dict[str, Any] = {}
        if "model" in t:
            kw["model"] = self.enum(t["model"], path + ("model",), REFLECTION_MODELS)
        for key in ("ambient", "diffuse", "specular", "emission", "color"):
            if key in t:
                kw[key] = self.vec3(t[key], path + (key,), nonneg=True)
        if "shininess" in t:
            kw["shininess"] = self.number(t["shininess"], path + ("shininess",), lo=0)
        if "opacity" in t:
            kw["opacity"] = self.number(t["opacity"], path + ("opacity",), lo=0, hi=1)
        self.material_transparency(t, path, kw)
        self.material_lighting(t, path, kw)
        for key in ("ka", "kd", "ks"):
            if key in t:
                kw[key] = self.number(t[key], path + (key,), lo=0, hi=1)

        for k, term in (("ka", "ambient"), ("kd", "diffuse")):
            if k in t and term in t:
                self.err.add(
                    path + (k,),
                    f"expected either {k} (with color) or an explicit {term}, got both",
                )
                kw[k] = INVALID
            elif k in t and "color" not in t:
                self.err.add(path + (k,), f"expected a color for {k} to scale, got no color")
                kw[k] = INVALID
        if "color" in t and "ambient" in t and "diffuse" in t:
            self.err.add(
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

    def objects(self, v: object, material_names: set[str]) -> tuple[SceneObject, ...]:
        out = []
        for i, item in enumerate(self.array_of_tables(v, ("objects",), "[[objects]]")):
            obj = self.object(item, ("objects", i), material_names)
            if isinstance(obj, tuple):  # a `file` object, expanded by its OBJ's materials
                out.extend(obj)
            elif obj is not INVALID:
                out.append(obj)
        return tuple(out)

    def object(self, v: object, path: tuple, material_names: set[str]) -> Any:
        if not isinstance(v, Mapping):
            return self.fail(path, "a table", v)
        t = v
        mesh_value = t.get("mesh", _MISSING)
        primitive = mesh_value if isinstance(mesh_value, str) and mesh_value in PRIMITIVES else None
        params = PRIMITIVE_PARAMETERS[primitive] if primitive is not None else {}
        allowed = OBJECT_KEYS + tuple(params)
        for key in t:
            if key in allowed:
                continue
            if key in _ALL_PRIMITIVE_PARAMS and isinstance(mesh_value, str) and primitive is None:
                continue  # the unknown primitive name is the error worth reporting
            extra = None
            if key in _ALL_PRIMITIVE_PARAMS:
                if primitive is not None:
                    extra = f"not a parameter of {primitive!r} (its parameters: {', '.join(params) or 'none'})"
                else:
                    extra = "primitive parameters need mesh = '<primitive name>'"
            self.unknown_key(path + (key,), allowed, extra)

        kw: dict[str, Any] = {}
        has_mesh, has_file = "mesh" in t, "file" in t
        mesh: Any = INVALID
        if has_mesh and has_file:
            self.err.add(path, "expected either mesh or file, got both")
        elif not has_mesh and not has_file:
            self.err.add(path, "expected a mesh (a primitive name or an inline table) or a file, got neither")
        elif has_mesh:
            mesh = self.mesh(mesh_value, path + ("mesh",), t, params)
        else:
            mesh = self.mesh_file(t["file"], path + ("file",))
        if "material" in t:
            name = self.string(t["material"], path + ("material",), "a material name")
            if name is not INVALID and name != "default" and name not in material_names:
                guess = _did_you_mean(name, sorted(material_names))
                hint = f"; did you mean {guess!r}?" if guess is not None else ""
                defined = ", ".join(repr(n) for n in sorted(material_names)) or "none"
                self.err.add(
                    path + ("material",),
                    f"expected a material defined under [materials] (defined: {defined}) or 'default', "
                    f"got {name!r}{hint}",
                )
                name = INVALID
            kw["material"] = name
        if "transform" in t:
            kw["transform"] = self.transform(t["transform"], path + ("transform",))
        if "cull" in t:
            kw["cull_backfaces"] = self.boolean(t["cull"], path + ("cull",))
        if "back_material" in t:
            kw["back_material"] = self.material_name(t["back_material"], path + ("back_material",), material_names)
        if "name" in t:
            kw["name"] = self.string(t["name"], path + ("name",))
        else:
            kw["name"] = f"objects[{path[-1]}]"
        if mesh is INVALID or any(x is INVALID for x in kw.values()):
            return INVALID
        if mesh.kind == "file":
            # OBJ/MTL import (obj_scene.py): parse the OBJ; without a `material`
            # it becomes one object per `usemtl` group with the file's materials.
            from rasterizer.scene.obj_scene import ObjImport

            if self.obj_import is None:
                self.obj_import = ObjImport(self.err)
            return self.obj_import.expand(SceneObject(mesh=mesh, **kw), path, named_material="material" in t)
        return SceneObject(mesh=mesh, **kw)

    def mesh(self, v: object, path: tuple, obj: Mapping, params: Mapping[str, _Param]) -> Any:
        if isinstance(v, str):
            if v not in PRIMITIVES:
                guess = _did_you_mean(v, PRIMITIVES)
                hint = f"; did you mean {guess!r}?" if guess is not None else ""
                if guess is None and ("." in v or "/" in v or "\\" in v):
                    hint = f"; for a mesh file write file = {v!r}"
                self.err.add(path, f"expected a primitive name ({_one_of(PRIMITIVES)}), got {v!r}{hint}")
                return INVALID
            values: dict[str, float | int] = {}
            bad = False
            for key, p in params.items():
                if key in obj:
                    x = self.number(obj[key], path[:-1] + (key,), integer=p.integer, lo=p.lo, hi=p.hi, lo_open=p.lo_open)
                    bad |= x is INVALID
                    values[key] = x
                else:
                    values[key] = p.default
            if bad:
                return INVALID
            return MeshSpec(kind="primitive", primitive=v, params=MappingProxyType(values))
        if isinstance(v, Mapping):
            return self.inline_mesh(v, path)
        return self.fail(
            path, f"a primitive name ({_one_of(PRIMITIVES)}) or an inline table {{positions, faces}}", v
        )

    def mesh_file(self, v: object, path: tuple) -> Any:
        if isinstance(v, os.PathLike):
            v = os.fspath(v)
        if not isinstance(v, str):
            return self.fail(path, "a path to a mesh file (a string)", v)
        if not v:
            return self.fail(path, "a path to a mesh file", v)
        p = Path(v)
        full = p if self.base_dir is None or p.is_absolute() else self.base_dir / p
        try:
            exists, is_file = full.exists(), full.is_file()
        except (OSError, ValueError):  # e.g. an embedded NUL or a name too long
            exists = is_file = False
        if not exists:
            where = "" if full == p else f" (looked for {str(full)!r})"
            self.err.add(path, f"mesh file {v!r} does not exist{where}")
            return INVALID
        if not is_file:
            self.err.add(path, f"expected a mesh file, got {v!r}, which is not a regular file")
            return INVALID
        return MeshSpec(kind="file", path=full)

    def inline_mesh(self, t: Mapping, path: tuple) -> Any:
        for key in t:
            if key not in INLINE_MESH_KEYS:
                self.unknown_key(path + (key,), INLINE_MESH_KEYS)
        for key in ("positions", "faces"):
            if key not in t:
                self.err.add(path + (key,), "missing; an inline mesh needs positions and faces")
        positions = self.points(t["positions"], path + ("positions",), "vertex") if "positions" in t else INVALID
        n_vertices = None if positions is INVALID else len(positions)
        faces = self.faces(t["faces"], path + ("faces",), n_vertices) if "faces" in t else INVALID
        normals = None
        if "normals" in t:
            normals = self.points(t["normals"], path + ("normals",), "normal", nonzero=True)
            if normals is not INVALID and n_vertices is not None and len(normals) != n_vertices:
                normals = self.fail(
                    path + ("normals",),
                    f"{n_vertices} normals (one per vertex, like positions)",
                    None,
                    got_text=str(len(normals)),
                )
        if positions is INVALID or faces is INVALID or normals is INVALID:
            return INVALID
        return MeshSpec(kind="inline", positions=positions, faces=faces, normals=normals)

    def _too_many(self, path: tuple, bad: int, what: str) -> None:
        if bad > MAX_ROW_ERRORS:
            self.err.add(path, f"... and {bad - MAX_ROW_ERRORS} more bad {what}")

    def points(self, v: object, path: tuple, what: str, *, nonzero: bool = False) -> Any:
        """A (N, 3) array of finite numbers, returned as a read-only float64 copy."""
        expected = "a list of [x, y, z] rows or an (N, 3) array"
        if isinstance(v, np.ndarray):
            if v.dtype.kind not in "iuf" or v.ndim != 2 or v.shape[1] != 3:
                if v.ndim == 0 or v.dtype.kind != "O":
                    return self.fail(path, expected, v)
                v = list(v)  # ragged object array: check row by row below
            else:
                arr = np.array(v, dtype=np.float64)
                ok = np.isfinite(arr).all(axis=1)
                if nonzero:
                    ok &= arr.any(axis=1)
                bad_rows = np.flatnonzero(~ok)
                for i in bad_rows[:MAX_ROW_ERRORS]:
                    self.fail(path + (int(i),), "3 finite numbers" + (", not all zero" if nonzero else ""),
                              None, got_text=_fmt_vec(arr[i].tolist()))
                self._too_many(path, len(bad_rows), f"{what} rows")
                if len(bad_rows):
                    return INVALID
                arr.flags.writeable = False
                return arr
        if not isinstance(v, (list, tuple)):
            return self.fail(path, expected, v)
        rows = []
        bad = 0
        for i, row in enumerate(v):
            items = _as_row(row)
            ok = (
                items is not None
                and len(items) == 3
                and all(_is_number(x) for x in items)
            )
            if ok:
                vec = [_to_float(x) for x in items]  # type: ignore[union-attr]
                ok = all(math.isfinite(x) for x in vec) and (not nonzero or any(vec))
            if not ok:
                bad += 1
                if bad <= MAX_ROW_ERRORS:
                    self.fail(path + (i,), "3 finite numbers" + (", not all zero" if nonzero else ""), row)
                continue
            rows.append(vec)
        self._too_many(path, bad, f"{what} rows")
        if bad:
            return INVALID
        arr = np.array(rows, dtype=np.float64).reshape(len(rows), 3)
        arr.flags.writeable = False
        return arr

    def faces(self, v: object, path: tuple, n_vertices: int | None) -> Any:
        expected = "a list of faces (lists of 3 or more vertex indices) or an (F, k) integer array"
        if isinstance(v, np.ndarray):
            if v.dtype.kind in "iu" and v.ndim == 2:
                if v.shape[1] < 3 and v.shape[0] > 0:
                    return self.fail(path, "faces of 3 or more vertex indices", v)
                arr = v.astype(np.int64)
                bad_mask = (arr < 0).any(axis=1)
                if n_vertices is not None:
                    bad_mask |= (arr >= n_vertices).any(axis=1)
                bad_rows = np.flatnonzero(bad_mask)
                for i in bad_rows[:MAX_ROW_ERRORS]:
                    self.fail(path + (int(i),), self._index_range(n_vertices), None,
                              got_text=_fmt_vec(arr[i].tolist()))
                self._too_many(path, len(bad_rows), "faces")
                if len(bad_rows):
                    return INVALID
                return tuple(map(tuple, arr.tolist()))
            if v.dtype.kind == "O" and v.ndim == 1:
                v = list(v)
            else:
                return self.fail(path, expected, v)
        if not isinstance(v, (list, tuple)):
            return self.fail(path, expected, v)
        out = []
        bad = 0
        for i, face in enumerate(v):
            problem = None
            items = _as_row(face)
            if items is None or not all(_is_int(x) for x in items):
                problem = ("a list of integer vertex indices", describe(face))
            elif len(items) < 3:
                problem = ("3 or more vertex indices", str(len(items)))
            else:
                idx = [int(x) for x in items]
                if min(idx) < 0 or (n_vertices is not None and max(idx) >= n_vertices):
                    problem = (self._index_range(n_vertices), _fmt_vec(idx))
            if problem is not None:
                bad += 1
                if bad <= MAX_ROW_ERRORS:
                    self.fail(path + (i,), problem[0], None, got_text=problem[1])
                continue
            out.append(tuple(idx))
        self._too_many(path, bad, "faces")
        if bad:
            return INVALID
        return tuple(out)

    @staticmethod
    def _index_range(n_vertices: int | None) -> str:
        if n_vertices is None:
            return "vertex indices >= 0"
        if n_vertices == 0:
            return "vertex indices, but there are no vertices"
        return f"vertex indices in [0, {n_vertices - 1}] ({n_vertices} vertices)"

    def transform(self, v: object, path: tuple) -> Any:
        t = self.table(v, path, TRANSFORM_KEYS)
        if t is None:
            return INVALID
        kw: dict[str, Any] = {}
        for key in ("translate", "rotate"):
            if key in t:
                kw[key] = self.vec3(t[key], path + (key,))
        if "scale" in t:
            kw["scale"] = self.scale(t["scale"], path + ("scale",))
        if "matrix" in t:
            kw["matrix"] = self.matrix(t["matrix"], path + ("matrix",))
        if any(x is INVALID for x in kw.values()):
            return INVALID
        return Transform(**kw)

    def scale(self, v: object, path: tuple) -> Any:
        # A zero scale flattens the object and leaves its normals undefined.
        what = "a nonzero number or 3 nonzero numbers"
        if _is_number(v):
            s = _to_float(v)
            if not math.isfinite(s) or s == 0:
                return self.fail(path, what, v)
            return (s, s, s)
        row = _as_row(v)
        if row is None or len(row) != 3 or not all(_is_number(x) for x in row):
            return self.fail(path, what, v)
        out = tuple(_to_float(x) for x in row)
        if not all(math.isfinite(x) and x != 0 for x in out):
            return self.fail(path, what, v, got_text=_fmt_vec(row))
        return out

    def matrix(self, v: object, path: tuple) -> Any:
        what = "a 4x4 matrix (4 rows of 4 numbers, row-major) with an invertible upper-left 3x3"
        if isinstance(v, np.ndarray):
            if v.dtype.kind not in "iuf" or v.shape != (4, 4):
                return self.fail(path, what, v)
            rows = v.astype(np.float64).tolist()
        else:
            outer = _as_row(v)
            if outer is None or len(outer) != 4:
                return self.fail(path, what, v)
            rows = []
            for row in outer:
                items = _as_row(row)
                if items is None or len(items) != 4 or not all(_is_number(x) for x in items):
                    return self.fail(path, what, v)
                rows.append([_to_float(x) for x in items])
        m = np.array(rows, dtype=np.float64)
        if not np.isfinite(m).all():
            return self.fail(path, what, v, got_text="a matrix with nan or inf entries")
        with np.errstate(all="ignore"):
            singular = np.linalg.det(m[:3, :3]) == 0
        if singular:
            return self.fail(path, what, v, got_text="a singular matrix")
        return tuple(tuple(float(x) for x in row) for row in rows)


def scene_from_dict(
    d: Mapping, *, source: str = "<dict>", base_dir: Path | str | None = None
) -> Scene:
    """Validate a scene dict (TOML structure, DESIGN section 4) into a `Scene`.

    Raises one `SceneError` listing every problem found. `source` prefixes
    each message; `base_dir` is where relative mesh file paths resolve (the
    current directory when None).
    """
    source = str(source)
    base = Path(base_dir) if base_dir is not None else None
    v = _Validator(source, base)
    scene = v.scene(d)
    v.err.raise_if_any()
    assert scene is not None  # a non-table top level always records an error
    return scene
