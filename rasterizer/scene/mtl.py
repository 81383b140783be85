"""Wavefront MTL material libraries: each `newmtl` becomes a schema `Material`.

The mapping is OpenGL-style (as glMaterial): ambient = Ka, diffuse = Kd,
specular = Ks, emission = Ke, shininess = Ns (clamped to >= 0, the range the
scene validator allows), opacity = d, or 1 - Tr when only Tr is given. A
statement a material does not give keeps the schema's default (OpenGL's).

`illum` chooses the reflection model from the terms it turns on:

  ====  =========================================  ==============  ==========================
  illum  terms (MTL spec)                           model           dropped (with a warning)
  ====  =========================================  ==============  ==========================
  0      colour, no lighting                        unlit (Kd)      -
  1      ambient + diffuse                          lambert         -
  2      + specular highlight                       blinn-phong     -
  3      + ray-traced reflection                    blinn-phong     reflection
  4      glass + ray-traced reflection              blinn-phong     glass, reflection
  5      Fresnel + ray-traced reflection            blinn-phong     Fresnel reflection
  6      refraction + ray-traced reflection         blinn-phong     refraction, reflection
  7      Fresnel refraction + reflection            blinn-phong     Fresnel refraction, ...
  8      reflection map (no ray trace)              blinn-phong     reflection (map)
  9      glass, no ray trace                        blinn-phong     glass
  10     shadows cast onto invisible surfaces       blinn-phong     shadows on invisible surfaces
  ====  =========================================  ==============  ==========================

Models 3-10 keep the local terms illum 2 has (and the transparency d gives);
what they ask beyond that is named in a warning. Without `illum` a material
is illum 2 (with Ks absent that is plain Lambert anyway).

`map_Kd [options] file` is the diffuse colour map and `map_d [options] file`
the opacity map of cut-outs (docs/scene-format.md, "Textures", "Cut-outs");
`map_Ks` (times Ks), `map_Ka` (times Ka), `map_Ns` (times Ns) and the
tangent-space normal map `map_Bump` / `bump` / `norm` are the surface maps
("Specular, shininess, ambient and normal maps"). The file resolves relative to the MTL file (`MtlData.map_lines`
keeps its line, so the OBJ import can name it when the image cannot be
used). Of its options, `-clamp on` selects clamping (else repeat) and `-s u
[v [w]]` and `-o u [v [w]]` scale and offset the texture coordinates (u' =
s u + o, as Blender's importer applies them), and a normal map's `-bm m`
scales its tangent-space x and y; the others (`-blendu`,
`-blendv`, `-boost`, `-cc`, `-imfchan`, `-mm`, `-t`, `-texres`,
`-type`) are read past with one note each. The other texture maps (`disp`,
`decal`, `refl`), `Tf`, `sharpness` and the PBR extension (`Pr`, `Pm`, ...) are
tolerated and ignored, one note per statement kind collected into the
warnings.

Anything else is a line the reader cannot use. Read leniently (the
default), it is skipped and counted by kind (`PROBLEMS`), one warning per
kind: a statement with a bad value leaves that value at the schema's default,
a second `newmtl` of one name is skipped with its statements (the first
definition is used), and so is a `newmtl` without a name. With
`strict=True` each is an error: `file:LINE: message`, up to MAX_ERRORS bad
lines collected before one SceneError is raised.
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Material
from rasterizer.scene.files import QUOTE_CHARS, excerpt
from rasterizer.scene.wavefront import MAX_LINE_BYTES, OVERLONG, Problem, Tally, read_lines, statements

__all__ = ["MAP_KEYWORDS", "MtlData", "parse_mtl", "read_mtl", "ILLUM_MODELS", "MAX_ERRORS", "PROBLEMS", "SHININESS_MIN",
           "SHININESS_MAX"]

MAX_ERRORS = 20

#: Ns is clamped to the range the scene validator accepts for `shininess`.
SHININESS_MIN = 0.0
SHININESS_MAX = math.inf


@dataclass(frozen=True)
class _Illum:
    model: str
    dropped: str | None = None  # what the model asks for that is not rendered
    needs: str | None = None  # what that would need


#: illum 0-10: the reflection model rendered and what is dropped (module docstring).
ILLUM_MODELS: Mapping[int, _Illum] = {
    0: _Illum("unlit"),
    1: _Illum("lambert"),
    2: _Illum("blinn-phong"),
    3: _Illum("blinn-phong", "reflection", "ray tracing"),
    4: _Illum("blinn-phong", "glass with reflection", "ray tracing"),
    5: _Illum("blinn-phong", "Fresnel reflection", "ray tracing"),
    6: _Illum("blinn-phong", "refraction", "ray tracing"),
    7: _Illum("blinn-phong", "Fresnel refraction", "ray tracing"),
    8: _Illum("blinn-phong", "reflection", "a reflection map"),
    9: _Illum("blinn-phong", "glass (highlights unattenuated by transparency)", "a glass model"),
    10: _Illum("blinn-phong", "shadows cast onto invisible surfaces", "shadow casting"),
}

_COLOURS = {"Ka": "ambient", "Kd": "diffuse", "Ks": "specular", "Ke": "emission"}

# Statements read and dropped, with the reason given in the note.
_IGNORED = {
    "Tf": "transmission filter colour needs ray tracing",
    "sharpness": "reflection-map sharpness needs reflection maps",
    "disp": "texture maps are not supported",
    "decal": "texture maps are not supported",
    "refl": "reflection maps are not supported",
    "Pr": "the PBR extension is not supported",
    "Pm": "the PBR extension is not supported",
    "Ps": "the PBR extension is not supported",
    "Pc": "the PBR extension is not supported",
    "Pcr": "the PBR extension is not supported",
    "aniso": "the PBR extension is not supported",
    "anisor": "the PBR extension is not supported",
}

# CIE XYZ to linear sRGB (D65), for `Ka xyz X Y Z`.
_XYZ_TO_RGB = (
    (3.2404542, -1.5371385, -0.4985314),
    (-0.9692660, 1.8760108, 0.0415560),
    (0.0556434, -0.2040259, 1.0572252),
)


@dataclass(frozen=True)
class MtlData:
    materials: Mapping[str, Material]  # by `newmtl` name, in file order
    warnings: tuple[str, ...] = ()
    # (material name, statement) -> (line, file name as written) of each texture map used.
    map_lines: Mapping[tuple[str, str], tuple[int, str]] = dataclasses.field(default_factory=dict)


#: Texture map options (`map_Kd -opt ...`): how many values each takes, (least, most).
MAP_OPTIONS = {"-blendu": (1, 1), "-blendv": (1, 1), "-bm": (1, 1), "-boost": (1, 1), "-cc": (1, 1),
               "-clamp": (1, 1), "-imfchan": (1, 1), "-mm": (1, 2), "-o": (1, 3), "-s": (1, 3), "-t": (1, 3),
               "-texres": (1, 1), "-type": (1, 1)}
#: The options every texture map honours; the rest are read past with a note.
_USED_MAP_OPTIONS = ("-clamp", "-o", "-s")
#: The texture maps applied, and the Material field each sets. `map_Bump`, `bump` and `norm`
#: are all read as a tangent-space normal map (docs/scene-format.md, "Specular, shininess,
#: ambient and normal maps").
_USED_MAPS = {"map_Kd": "diffuse_map", "map_d": "opacity_map", "map_Ks": "specular_map",
              "map_Ns": "shininess_map", "map_Ka": "ambient_map", "map_Bump": "normal_map",
              "map_bump": "normal_map", "bump": "normal_map", "norm": "normal_map"}
#: The normal-map statements, which honour `-bm` (the bump multiplier) too.
_NORMAL_MAPS = ("map_Bump", "map_bump", "bump", "norm")
#: Every texture map statement applied -> the Material field it sets.
MAP_KEYWORDS = _USED_MAPS
#: The order maps are read in (the last one's -clamp, -s and -o win).
_MAP_ORDER = ("norm", "map_Bump", "map_bump", "bump", "map_Ka", "map_Ns", "map_Ks", "map_d", "map_Kd")


def _map_statement(args: list[str], keyword: str) -> tuple[str, dict[str, list[str]]]:
    """(file name, {option: values}) of a texture map statement's arguments."""
    options: dict[str, list[str]] = {}
    i = 0
    while i < len(args) and args[i].startswith("-") and args[i].lower() in MAP_OPTIONS:
        opt = args[i].lower()
        least, most = MAP_OPTIONS[opt]
        values = []
        i += 1
        while i < len(args) and len(values) < most:
            if len(values) >= least and not _is_number(args[i]):
                break
            values.append(args[i])
            i += 1
        if len(values) < least:
            raise _MtlError(f"{keyword}: option {opt} expects a value, got none")
        options[opt] = values
    if i >= len(args):
        raise _MtlError(f"{keyword}: expected an image file name after the options, got none")
    return " ".join(args[i:]), options


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


#: What a lenient read skips, by kind (every one an error in strict mode).
PROBLEMS: dict[str, Problem] = {
    "value": Problem("statement with a bad value", "statements with bad values",
                     "each material keeps its earlier value for it, or the default"),
    "unknown": Problem("unknown statement", "unknown statements"),
    "orphan": Problem("statement before any newmtl", "statements before any newmtl"),
    "unnamed": Problem("newmtl without a name", "newmtl statements without a name",
                       "the statements up to the next newmtl are skipped too"),
    "twice": Problem("material defined a second time", "materials defined a second time",
                     "the first definition is used and the later one's statements are skipped"),
    "overlong": Problem(f"line over {MAX_LINE_BYTES >> 20} MiB", f"lines over {MAX_LINE_BYTES >> 20} MiB",
                        "the limit for a line or statement"),
}


class _MtlError(Exception):
    """One bad MTL statement; collected into the file's SceneError (strict),
    or counted by `kind` (a key of PROBLEMS), with `name` for the warning."""

    def __init__(self, message: str, kind: str = "value", name: str | None = None):
        super().__init__(message)
        self.kind, self.name = kind, name


def _shown(numbers: str) -> str:
    """Number tokens as written, unquoted, or an `excerpt` of them when long."""
    return numbers if len(numbers) <= QUOTE_CHARS else excerpt(numbers)


def _number(tok: str, what: str) -> float:
    try:
        x = float(tok)
    except ValueError:
        raise _MtlError(f"{what}: expected a number, got {excerpt(tok)}") from None
    if not math.isfinite(x):
        raise _MtlError(f"{what}: expected a finite number, got {excerpt(tok)}")
    return x


def _fraction(args: list[str], what: str) -> float:
    if len(args) != 1:
        raise _MtlError(f"{what}: expected 1 number in [0, 1], got {len(args)}")
    x = _number(args[0], what)
    if not 0.0 <= x <= 1.0:
        raise _MtlError(f"{what}: expected a number in [0, 1], got {_shown(args[0])}")
    return x


def _colour(args: list[str], what: str) -> tuple[tuple[float, float, float] | None, str | None]:
    """`r [g b]`, `xyz x [y z]` or `spectral file [factor]` -> (rgb or None, note)."""
    if args and args[0] == "spectral":
        return None, "spectral curves are not supported"
    xyz = bool(args) and args[0] == "xyz"
    if xyz:
        args = args[1:]
    if len(args) not in (1, 3):
        raise _MtlError(f"{what}: expected r g b (or one number for all three), got {len(args)} numbers")
    values = [_number(tok, what) for tok in args]
    if len(values) == 1:
        values *= 3
    if xyz:
        values = [max(0.0, sum(m * v for m, v in zip(row, values))) for row in _XYZ_TO_RGB]
    elif any(v < 0 for v in values):
        raise _MtlError(f"{what}: expected numbers >= 0, got {_shown(' '.join(args))}")
    return (values[0], values[1], values[2]), None


class _Pending:
    """One material being read: its statements and where they were."""

    def __init__(self, name: str, line: int):
        self.name = name
        self.line = line
        self.values: dict[str, object] = {}

    def set(self, key: str, value: object) -> None:
        self.values[key] = value


def _material(p: _Pending, source: str, warnings: list[str]) -> Material:
    v = p.values
    illum = v.get("illum", 2)
    spec = ILLUM_MODELS[illum]
    kw: dict[str, object] = {"model": spec.model}
    for key, field in _COLOURS.items():
        if key in v:
            kw[field] = v[key]
    if "Ns" in v:
        ns = v["Ns"]
        clamped = min(max(ns, SHININESS_MIN), SHININESS_MAX)
        if clamped != ns:
            warnings.append(f"{source}: material {excerpt(p.name)}: Ns {ns:g} clamped to {clamped:g}")
        kw["shininess"] = clamped
    if "d" in v:
        kw["opacity"] = v["d"]
        if "Tr" in v and not math.isclose(v["d"] + v["Tr"], 1.0, abs_tol=1e-6):
            warnings.append(
                f"{source}: material {excerpt(p.name)}: d {v['d']:g} and Tr {v['Tr']:g} disagree; using d"
            )
    elif "Tr" in v:
        kw["opacity"] = 1.0 - v["Tr"]
    if spec.model == "unlit":
        # The pixel is Kd (+ Ke): no ambient, no specular.
        kw["ambient"] = (0.0, 0.0, 0.0)
        kw["specular"] = (0.0, 0.0, 0.0)
        kw.pop("shininess", None)
    elif spec.model == "lambert":
        kw["specular"] = (0.0, 0.0, 0.0)
        kw.pop("shininess", None)
    if spec.dropped is not None:
        warnings.append(
            f"{source}: material {excerpt(p.name)}: illum {illum} asks for {spec.dropped}, "
            f"which needs {spec.needs}; rendered without it"
        )
    # The wrap, scale and offset are one set per material: where several maps give
    # options, map_Kd's win (it is read last), then map_Ks's, and so on.
    for keyword in _MAP_ORDER:
        if keyword in v:
            _texture_map(v[keyword], keyword, source, p.name, kw, warnings)
    return Material(name=p.name, **kw)  # type: ignore[arg-type]


def _texture_map(statement, keyword: str, source: str, material: str, kw: dict, warnings: list[str]) -> None:
    """`map_Kd`'s or `map_d`'s image (relative to the MTL file, not yet checked: the OBJ
    import checks and decodes it, `scene.obj_scene`) and its honoured options."""
    name, options, line = statement
    path = Path(name.replace("\\", "/"))
    field = _USED_MAPS[keyword]
    if field in kw:
        # Two statements for one map (bump and norm): the later one in _MAP_ORDER is kept.
        warnings.append(f"{source}:{line}: material {excerpt(material)}: {keyword} names a second "
                        f"{field.replace('_', ' ')}; the first is kept")
        return
    kw[field] = path if path.is_absolute() else Path(source).parent / path
    if keyword in _NORMAL_MAPS and "-bm" in options:
        try:
            bm = float(options["-bm"][0])
        except ValueError:
            bm = math.nan
        if math.isfinite(bm):
            kw["bump_scale"] = bm
        else:
            warnings.append(f"{source}:{line}: material {excerpt(material)}: {keyword} -bm "
                            f"{_shown(options['-bm'][0])}: expected a finite number; ignored")
    clamp = options.get("-clamp")
    if clamp is not None:
        kw["texture_wrap"] = "clamp" if clamp[0].lower() == "on" else "repeat"
    for opt, key, default in (("-s", "texture_scale", 1.0), ("-o", "texture_offset", 0.0)):
        if opt in options:
            try:
                values = [float(x) for x in options[opt]]
            except ValueError:
                warnings.append(f"{source}:{line}: material {excerpt(material)}: {keyword} {opt} "
                                f"{_shown(' '.join(options[opt]))}: expected numbers; ignored")
                continue
            u = values[0]
            v = values[1] if len(values) > 1 else default
            if not (math.isfinite(u) and math.isfinite(v)) or (opt == "-s" and 0.0 in (u, v)):
                warnings.append(f"{source}:{line}: material {excerpt(material)}: {keyword} {opt} "
                                f"{_shown(' '.join(options[opt]))}: expected finite numbers"
                                f"{', not zero' if opt == '-s' else ''}; ignored")
                continue
            kw[key] = (u, v)


def parse_mtl(text: str | Iterable[list], source: str = "<mtl>", *, strict: bool = False) -> MtlData:
    """Parse MTL text, or the lines `wavefront.read_lines` reads from a file;
    `source` names it in error and warning messages. Lenient unless
    `strict` (module docstring)."""
    errors: list[str] = []
    tally = Tally()
    dropped = 0
    warnings: list[str] = []
    ignored: dict[str, list[int]] = {}  # statement -> lines, for one note each
    ignored_reason: dict[str, str] = {}
    pending: list[_Pending] = []
    first_line: dict[str, int] = {}
    current: _Pending | None = None

    def bad(lineno: int, message: str) -> None:
        nonlocal dropped
        if len(errors) < MAX_ERRORS:
            errors.append(f"{source}:{lineno}: {message}")
        else:
            dropped += 1

    def ignore(keyword: str, lineno: int, reason: str) -> None:
        ignored.setdefault(keyword, []).append(lineno)
        ignored_reason.setdefault(keyword, reason)

    for start, keyword, args in statements(text):
        try:
            if keyword == OVERLONG:
                if not strict and args[1] == "newmtl":
                    current = _Pending("", start)  # its statements are not the previous material's
                raise _MtlError(args[0], "overlong")
            if keyword == "newmtl":
                name = " ".join(args)
                if not strict:
                    # The statements of a material skipped below go to one never kept.
                    current = _Pending(name, start)
                if not name:
                    raise _MtlError("newmtl: expected a material name", "unnamed")
                if name in first_line:
                    raise _MtlError(f"material {excerpt(name)} defined twice (first on line {first_line[name]})",
                                    "twice", excerpt(name))
                first_line[name] = start
                current = _Pending(name, start)
                pending.append(current)
                continue
            known = keyword in _COLOURS or keyword in ("Ns", "d", "Tr", "Ni", "illum") or keyword in _USED_MAPS
            ignorable = keyword in _IGNORED or (keyword.startswith("map_") and keyword not in _USED_MAPS)
            if not known and not ignorable:
                raise _MtlError(f"unknown statement {excerpt(keyword)}", "unknown", excerpt(keyword))
            if current is None:
                raise _MtlError(f"{keyword} before any newmtl: expected newmtl NAME first", "orphan",
                               excerpt(keyword) if keyword.startswith("map_") else keyword)
            if ignorable:
                ignore(keyword, start, _IGNORED.get(keyword, "texture maps are not supported"))
            elif keyword in _COLOURS:
                rgb, note = _colour(args, keyword)
                if rgb is None:
                    ignore(f"{keyword} spectral", start, note or "")
                else:
                    current.set(keyword, rgb)
            elif keyword in _USED_MAPS:
                name, options = _map_statement(args, keyword)
                for opt in options:
                    if opt not in _USED_MAP_OPTIONS and not (opt == "-bm" and keyword in _NORMAL_MAPS):
                        ignore(f"{keyword} {opt}", start, "this texture option is not supported")
                current.set(keyword, (name, options, start))
            elif keyword == "Ns":
                if len(args) != 1:
                    raise _MtlError(f"Ns: expected 1 number, got {len(args)}")
                current.set("Ns", _number(args[0], "Ns"))
            elif keyword == "d":
                if args and args[0] == "-halo":
                    args = args[1:]
                    ignore("d -halo", start, "halo transparency is not supported; plain d used")
                current.set("d", _fraction(args, "d"))
            elif keyword == "Tr":
                current.set("Tr", _fraction(args, "Tr"))
            elif keyword == "Ni":
                # Optical density only matters for refraction (illum 6, 7),
                # which already warns; it is checked and not kept.
                if len(args) != 1:
                    raise _MtlError(f"Ni: expected 1 number, got {len(args)}")
                if _number(args[0], "Ni") <= 0:
                    raise _MtlError(f"Ni: expected a number > 0, got {_shown(args[0])}")
            elif keyword == "illum":
                if len(args) != 1:
                    raise _MtlError(f"illum: expected 1 integer in 0..10, got {len(args)}")
                try:
                    illum = int(args[0])
                except ValueError:
                    raise _MtlError(f"illum: expected an integer in 0..10, got {excerpt(args[0])}") from None
                if illum not in ILLUM_MODELS:
                    raise _MtlError(f"illum: expected an integer in 0..10, got {illum}")
                current.set("illum", illum)
        except _MtlError as e:
            if strict:
                bad(start, str(e))
            else:
                tally.add(e.kind, start, keyword if e.kind == "value" else e.name)

    if errors:
        if dropped:
            errors.append(f"{source}: ... and {dropped} more bad lines")
        raise SceneError(errors)

    for keyword, where in ignored.items():
        more = f" (and {len(where) - 1} more line{'s' if len(where) > 2 else ''})" if len(where) > 1 else ""
        warnings.append(f"{source}:{where[0]}: {keyword} ignored: {ignored_reason[keyword]}{more}")
    materials = {p.name: _material(p, source, warnings) for p in pending}
    map_lines = {}
    for p in pending:
        kept = set()
        for keyword in _MAP_ORDER:  # the statement each map field keeps (`_texture_map`)
            if keyword in p.values and _USED_MAPS[keyword] not in kept:
                kept.add(_USED_MAPS[keyword])
                name, _, line = p.values[keyword]
                map_lines[(p.name, keyword)] = (line, name)
    skipped = [skip.warning(source) for skip in tally.skips(PROBLEMS)]
    return MtlData(materials=materials, warnings=tuple(skipped + warnings), map_lines=map_lines)


def read_mtl(path: str | Path, *, strict: bool = False) -> MtlData:
    """Read an MTL file (lenient unless `strict`). Missing file:
    FileNotFoundError; bad content (strict): SceneError."""
    return parse_mtl(read_lines(path, "MTL"), str(path), strict=strict)
