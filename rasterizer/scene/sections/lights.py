"""[ambient] and [[lights]]: the global ambient colour, and each point, directional, spot or area light.

An area light (rectangle or disk) is validated here and replaced by its
sample lights (`scene.area_lights`), so the rest of the renderer sees spots."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from rasterizer.scene.area_lights import (
    AREA_ATTENUATION,
    AREA_SAMPLES_DEFAULT,
    AREA_SAMPLES_MAX,
    AREA_SHADOW_MAP_SIZE,
    AREA_SHAPES,
    sample_lights,
)
from rasterizer.scene.world_range import point as world_point
from rasterizer.scene.checks import INVALID, MISSING, Validator, fmt_vec, one_of
from rasterizer.scene.schema import LIGHT_TYPES, SHADOW_MAP_MAX, SHADOW_MAP_MIN, Light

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
    "shadows",
)
AREA_LIGHT_KEYS = (
    "type",
    "shape",
    "position",
    "normal",
    "tangent",
    "size",
    "radius",
    "color",
    "ambient",
    "diffuse",
    "specular",
    "intensity",
    "attenuation",
    "samples",
    "shadows",
    "shadow_map_size",
)

#: Light types of other renderers that this one cannot simulate, with why:
#: a scene naming one renders without it and warns.
UNSUPPORTED_LIGHT_TYPES = {
    "hemisphere": "sky/ground ambient is not modelled; use [ambient]",
    "environment": "image-based lighting is not modelled",
}


def check_ambient(v: Validator, value: object) -> Any:
    """[ambient]'s colour, or INVALID when the table is missing, has none or is wrong (Scene's default then)."""
    if value is MISSING:
        return INVALID
    path = ("ambient",)
    t = v.table(value, path, AMBIENT_KEYS, what="a table such as {color = [0.2, 0.2, 0.2]}")
    if t is None or "color" not in t:
        return INVALID
    return v.vec3(t["color"], path + ("color",), nonneg=True)


def check_lights(v: Validator, value: object) -> tuple[Light, ...]:
    """The valid lights of [[lights]]; an unsupported type is left out with a
    warning; an area light becomes its sample lights (`scene.area_lights`)."""
    out = []
    for i, item in enumerate(v.array_of_tables(value, ("lights",), "[[lights]]")):
        kind = item.get("type") if isinstance(item, Mapping) else None
        if not isinstance(kind, str):
            kind = None  # `_light` says what is wrong with it (an array compared with == is not a bool)
        if kind == "area":
            out.extend(_area_light(v, item, ("lights", i), i))
            continue
        if isinstance(kind, str) and kind in UNSUPPORTED_LIGHT_TYPES:
            # A light the renderer knows of but cannot do: rendered without
            # it, and said so (never silently dropped).
            v.warnings.append(
                f"{v.err.source}: lights[{i}]: {kind} lights are not supported "
                f"({UNSUPPORTED_LIGHT_TYPES[kind]}); the light is left out"
            )
            continue
        light = _light(v, item, ("lights", i))
        if light is not INVALID:
            out.append(light)
    return tuple(out)


def _light(v: Validator, value: object, path: tuple) -> Any:
    t = v.table(value, path, LIGHT_KEYS)
    if t is None:
        return INVALID
    if "type" in t:
        kind = v.enum(t["type"], path + ("type",), LIGHT_TYPES + ("area",))
    else:
        v.err.add(path + ("type",), f"missing; expected {one_of(LIGHT_TYPES + ('area',))}")
        kind = INVALID
    kw: dict[str, Any] = {}
    if "position" in t:
        kw["position"] = world_point(v, t["position"], path + ("position",))
    if "direction" in t:
        direction = v.vec3(t["direction"], path + ("direction",), nonzero=True)
        if direction is not INVALID:
            norm = math.hypot(*direction)  # hypot neither overflows nor underflows
            direction = tuple(x / norm for x in direction)
        kw["direction"] = direction
    colours = {}
    for key in ("color", "ambient", "diffuse", "specular"):
        if key in t:
            colours[key] = v.vec3(t[key], path + (key,), nonneg=True)
    intensity = 1.0
    if "intensity" in t:
        intensity = v.number(t["intensity"], path + ("intensity",), lo=0)
    if "attenuation" in t:
        att = v.vec3(t["attenuation"], path + ("attenuation",), nonneg=True)
        if att is not INVALID and not any(att):
            att = v.fail(
                path + ("attenuation",), "3 numbers >= 0, not all zero", att, got_text=fmt_vec(att)
            )
        kw["attenuation"] = att
    if "cutoff" in t:
        cutoff = v.number(t["cutoff"], path + ("cutoff",), what="a number in [0, 90] or 180")
        if cutoff is not INVALID and not (0 <= cutoff <= 90 or cutoff == 180):
            cutoff = v.fail(path + ("cutoff",), "a number in [0, 90] or 180", t["cutoff"])
        kw["cutoff"] = cutoff
    if "exponent" in t:
        kw["exponent"] = v.number(t["exponent"], path + ("exponent",), lo=0, hi=128)
    if "inner_cutoff" in t:
        inner = v.number(t["inner_cutoff"], path + ("inner_cutoff",), lo=0, hi=90)
        outer = kw.get("cutoff", 180.0)
        if inner is not INVALID and outer is not INVALID and not inner < outer <= 90:
            inner = v.fail(path + ("inner_cutoff",), "an angle below the cutoff (which must be <= 90)",
                           t["inner_cutoff"])
        kw["inner_cutoff"] = inner
    if "shadows" in t:
        kw["shadows"] = v.boolean(t["shadows"], path + ("shadows",))

    if kind is not INVALID:
        needs = {"point": ("position",), "directional": ("direction",), "spot": ("position", "direction")}[kind]
        for key in ("position", "direction"):
            if key in needs and key not in t:
                v.err.add(path + (key,), f"missing; a {kind} light needs a {key}")
            elif key not in needs and key in t:
                v.err.add(path + (key,), f"a {kind} light has no {key}; expected it only on " + (
                    "point and spot lights" if key == "position" else "directional and spot lights"))
        for key in ("cutoff", "exponent", "inner_cutoff"):
            if key in t and kind != "spot":
                v.err.add(path + (key,), f"only spot lights have a {key}; this is a {kind} light")
        if "attenuation" in t and kind == "directional":
            v.err.add(path + ("attenuation",), "a directional light is not attenuated (it has no position)")

    if kind is INVALID or any(x is INVALID for x in kw.values()) or intensity is INVALID:
        return INVALID
    if any(x is INVALID for x in colours.values()):
        return INVALID
    # `color` sets diffuse and specular; ambient stays black (OpenGL's GL_LIGHT0).
    base = colours.get("color")
    diffuse = colours.get("diffuse", base if base is not None else (1.0, 1.0, 1.0))
    specular = colours.get("specular", base if base is not None else (1.0, 1.0, 1.0))
    ambient = colours.get("ambient", (0.0, 0.0, 0.0))
    scaled = [tuple(intensity * x for x in c) for c in (ambient, diffuse, specular)]
    if not all(math.isfinite(x) for c in scaled for x in c):
        return v.fail(path + ("intensity",), "a number whose product with the colours is finite",
                      t.get("intensity"))
    return Light(type=kind, ambient=scaled[0], diffuse=scaled[1], specular=scaled[2], **kw)


def _area_light(v: Validator, value: object, path: tuple, index: int) -> tuple[Light, ...]:
    """An area light's sample lights, or () when it is invalid (the errors are recorded)."""
    t = v.table(value, path, AREA_LIGHT_KEYS)
    if t is None:
        return ()
    shape = v.enum(t["shape"], path + ("shape",), AREA_SHAPES) if "shape" in t else (
        "disk" if "radius" in t and "size" not in t else "rectangle")
    kw: dict[str, Any] = {}
    if "position" in t:
        kw["position"] = world_point(v, t["position"], path + ("position",))
    else:
        v.err.add(path + ("position",), "missing; an area light needs a position (its centre)")
        kw["position"] = INVALID
    if "normal" in t:
        kw["normal"] = v.vec3(t["normal"], path + ("normal",), nonzero=True)
    else:
        v.err.add(path + ("normal",), "missing; an area light needs a normal (the way its lit side faces)")
        kw["normal"] = INVALID
    if "tangent" in t:
        tangent = v.vec3(t["tangent"], path + ("tangent",), nonzero=True)
        n = kw["normal"]
        if tangent is not INVALID and n is not INVALID:
            cross = (n[1] * tangent[2] - n[2] * tangent[1], n[2] * tangent[0] - n[0] * tangent[2],
                     n[0] * tangent[1] - n[1] * tangent[0])
            if math.hypot(*cross) <= 1e-9 * math.hypot(*n) * math.hypot(*tangent):
                tangent = v.fail(path + ("tangent",), "a direction not parallel to the normal", t["tangent"])
        kw["tangent"] = tangent
    if shape == "rectangle":
        if "size" in t:
            size = t["size"]
            if (isinstance(size, (list, tuple)) and len(size) == 2
                    and all(v.number(x, path + ("size", k), lo=0, lo_open=True) is not INVALID
                            for k, x in enumerate(size))):
                kw["size"] = (float(size[0]), float(size[1]))
            else:
                kw["size"] = INVALID
                if not (isinstance(size, (list, tuple)) and len(size) == 2):
                    v.fail(path + ("size",), "[width, height], two numbers > 0", size)
        else:
            v.err.add(path + ("size",), "missing; a rectangle area light needs size = [width, height]")
            kw["size"] = INVALID
        if "radius" in t:
            v.err.add(path + ("radius",), "only a disk area light has a radius; this is a rectangle (size)")
    elif shape == "disk":
        if "radius" in t:
            kw["radius"] = v.number(t["radius"], path + ("radius",), lo=0, lo_open=True)
        else:
            v.err.add(path + ("radius",), "missing; a disk area light needs a radius")
            kw["radius"] = INVALID
        if "size" in t:
            v.err.add(path + ("size",), "only a rectangle area light has a size; this is a disk (radius)")
    samples = AREA_SAMPLES_DEFAULT
    if "samples" in t:
        samples = v.number(t["samples"], path + ("samples",), integer=True, lo=1, hi=AREA_SAMPLES_MAX)
    attenuation = AREA_ATTENUATION
    if "attenuation" in t:
        attenuation = v.vec3(t["attenuation"], path + ("attenuation",), nonneg=True)
        if attenuation is not INVALID and not any(attenuation):
            attenuation = v.fail(path + ("attenuation",), "3 numbers >= 0, not all zero", attenuation,
                                 got_text=fmt_vec(attenuation))
    shadows = v.boolean(t["shadows"], path + ("shadows",)) if "shadows" in t else None
    map_size = AREA_SHADOW_MAP_SIZE
    if "shadow_map_size" in t:
        map_size = v.number(t["shadow_map_size"], path + ("shadow_map_size",), integer=True, lo=SHADOW_MAP_MIN,
                            hi=SHADOW_MAP_MAX)
    colours = {key: v.vec3(t[key], path + (key,), nonneg=True) for key in ("color", "ambient", "diffuse", "specular")
               if key in t}
    intensity = v.number(t["intensity"], path + ("intensity",), lo=0) if "intensity" in t else 1.0
    if (shape is INVALID or any(x is INVALID for x in kw.values()) or INVALID in (samples, attenuation, shadows,
                                                                                  map_size, intensity)
            or any(x is INVALID for x in colours.values())):
        return ()
    # The colours are the emitter's radiance; `color` sets diffuse and specular, as for the other lights.
    base = colours.get("color")
    diffuse = colours.get("diffuse", base if base is not None else (1.0, 1.0, 1.0))
    specular = colours.get("specular", base if base is not None else (1.0, 1.0, 1.0))
    ambient = colours.get("ambient", (0.0, 0.0, 0.0))
    scaled = [tuple(intensity * x for x in c) for c in (ambient, diffuse, specular)]
    lights = sample_lights(index, shape, kw["position"], kw["normal"], samples, size=kw.get("size"),
                              radius=kw.get("radius"), tangent=kw.get("tangent"), ambient=scaled[0],
                              diffuse=scaled[1], specular=scaled[2], attenuation=attenuation, shadows=shadows,
                              shadow_map_size=map_size)
    if not all(math.isfinite(x) for c in (lights[0].ambient, lights[0].diffuse, lights[0].specular) for x in c):
        v.fail(path + ("intensity",), "a number whose product with the colours and the area is finite",
               t.get("intensity"))
        return ()
    return lights
