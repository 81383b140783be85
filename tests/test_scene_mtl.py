"""Wavefront MTL reading: field mapping, transparency, illum models, notes and errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from rasterizer.scene import SceneError
from rasterizer.scene.mtl import ILLUM_MODELS, MAX_ERRORS, MtlData, parse_mtl, read_mtl
from rasterizer.scene.schema import Material


def one(text, name="m"):
    data = parse_mtl(text, "m.mtl")
    assert isinstance(data, MtlData)
    return data.materials[name], data.warnings


def mtl_errors(text):
    with pytest.raises(SceneError) as info:
        parse_mtl(text, "m.mtl", strict=True)
    return info.value.errors


def test_fields_map_to_the_opengl_material():
    mat, warnings = one(
        """
newmtl m
Ka 0.1 0.2 0.3
Kd 0.4 0.5 0.6
Ks 0.7 0.8 0.9
Ke 0.01 0.02 0.03
Ns 42
d 0.75
illum 2
"""
    )
    assert mat == Material(
        name="m",
        model="blinn-phong",
        ambient=(0.1, 0.2, 0.3),
        diffuse=(0.4, 0.5, 0.6),
        specular=(0.7, 0.8, 0.9),
        emission=(0.01, 0.02, 0.03),
        shininess=42.0,
        opacity=0.75,
    )
    assert warnings == ()


def test_unset_fields_keep_the_schema_defaults():
    mat, _ = one("newmtl m\nKd 1 0 0\n")
    default = Material(name="m")
    assert mat.diffuse == (1.0, 0.0, 0.0)
    assert (mat.ambient, mat.specular, mat.shininess, mat.emission, mat.opacity) == (
        default.ambient, default.specular, default.shininess, default.emission, default.opacity)
    # No illum: the local model of illum 2.
    assert mat.model == "blinn-phong"


def test_one_number_colour_is_grey_and_xyz_is_converted():
    mat, _ = one("newmtl m\nKd 0.5\nKa xyz 0.95047 1.0 1.08883\n")
    assert mat.diffuse == (0.5, 0.5, 0.5)
    assert mat.ambient == pytest.approx((1.0, 1.0, 1.0), abs=1e-4)  # D65 white


def test_opacity_from_tr_when_only_tr_is_given():
    mat, warnings = one("newmtl m\nTr 0.25\n")
    assert mat.opacity == pytest.approx(0.75) and warnings == ()


def test_d_wins_over_tr():
    mat, warnings = one("newmtl m\nTr 0.25\nd 0.75\n")
    assert mat.opacity == 0.75 and warnings == ()
    mat, warnings = one("newmtl m\nd 0.5\nTr 0.9\n")
    assert mat.opacity == 0.5
    assert len(warnings) == 1 and "d 0.5 and Tr 0.9 disagree; using d" in warnings[0]
    assert warnings[0].startswith("m.mtl: material 'm': ")


def test_d_halo_uses_the_factor_with_a_note():
    mat, warnings = one("newmtl m\nd -halo 0.6\n")
    assert mat.opacity == 0.6
    assert warnings == ("m.mtl:2: d -halo ignored: halo transparency is not supported; plain d used",)


def test_shininess_is_clamped_to_the_allowed_range():
    mat, warnings = one("newmtl m\nNs -5\n")
    assert mat.shininess == 0.0
    assert warnings == ("m.mtl: material 'm': Ns -5 clamped to 0",)
    mat, warnings = one("newmtl m\nNs 1000\n")
    assert mat.shininess == 1000.0 and warnings == ()


# illum: (model, term named in the warning or None)
ILLUM_TABLE = {
    0: ("unlit", None),
    1: ("lambert", None),
    2: ("blinn-phong", None),
    3: ("blinn-phong", "reflection"),
    4: ("blinn-phong", "glass"),
    5: ("blinn-phong", "Fresnel reflection"),
    6: ("blinn-phong", "refraction"),
    7: ("blinn-phong", "Fresnel refraction"),
    8: ("blinn-phong", "reflection"),
    9: ("blinn-phong", "glass"),
    10: ("blinn-phong", "shadows"),
}


@pytest.mark.parametrize("illum", range(11))
def test_illum_models(illum):
    model, term = ILLUM_TABLE[illum]
    text = f"newmtl glass\nKa 0.1 0.1 0.1\nKd 0.2 0.4 0.8\nKs 1 1 1\nNs 90\nd 0.5\nillum {illum}\n"
    mat, warnings = one(text, "glass")
    assert mat.model == model == ILLUM_MODELS[illum].model
    assert mat.diffuse == (0.2, 0.4, 0.8) and mat.opacity == 0.5
    if model == "blinn-phong":
        assert mat.specular == (1.0, 1.0, 1.0) and mat.shininess == 90 and mat.ambient == (0.1, 0.1, 0.1)
    if term is None:
        assert warnings == ()
    else:
        (w,) = warnings
        assert w.startswith(f"m.mtl: material 'glass': illum {illum} asks for ")
        assert term in w and w.endswith("; rendered without it")


def test_illum_6_warning_text():
    _, warnings = one("newmtl glass\nillum 6\n", "glass")
    assert warnings == (
        "m.mtl: material 'glass': illum 6 asks for refraction, which needs ray tracing; rendered without it",
    )


def test_illum_0_is_the_diffuse_colour_only():
    mat, _ = one("newmtl m\nKa 1 1 1\nKd 0.3 0.6 0.9\nKs 1 1 1\nNs 10\nKe 0.1 0 0\nillum 0\n")
    assert mat.model == "unlit" and mat.diffuse == (0.3, 0.6, 0.9) and mat.emission == (0.1, 0.0, 0.0)
    assert mat.ambient == (0.0, 0.0, 0.0) and mat.specular == (0.0, 0.0, 0.0)


def test_illum_1_has_no_specular():
    mat, _ = one("newmtl m\nKa 0.2 0.2 0.2\nKd 0.8 0 0\nKs 1 1 1\nNs 10\nillum 1\n")
    assert mat.model == "lambert" and mat.specular == (0.0, 0.0, 0.0) and mat.ambient == (0.2, 0.2, 0.2)


def test_several_materials_in_file_order():
    data = parse_mtl("newmtl b\nKd 0 0 1\n\nnewmtl a\nKd 1 0 0\nnewmtl with space\n", "m.mtl")
    assert list(data.materials) == ["b", "a", "with space"]
    assert data.materials["b"].diffuse == (0.0, 0.0, 1.0) and data.materials["a"].name == "a"


def test_ignored_statements_give_one_note_each():
    text = """
newmtl a
map_Kd a.png
map_Ka -s 1 1 1 a.png
bump -bm 0.5 n.png
Tf 1 1 1
sharpness 60
refl -type sphere r.png
Pr 0.5
newmtl b
map_Kd b.png
map_Kd c.png
"""
    data = parse_mtl(text, "m.mtl")
    assert set(data.materials) == {"a", "b"}
    notes = {w.split(": ", 1)[1].split(" ignored")[0]: w for w in data.warnings}
    # map_Kd is read (the diffuse map, relative to the MTL file; a second one replaces the first),
    # and so are map_Ka (the ambient map) and bump (a normal map, with its -bm multiplier);
    # refl is still a note.
    assert set(notes) == {"Tf", "sharpness", "refl", "Pr"}
    assert data.materials["a"].ambient_map == Path("a.png")
    assert data.materials["a"].normal_map == Path("n.png") and data.materials["a"].bump_scale == 0.5
    assert data.materials["a"].diffuse_map == Path("a.png")
    assert data.materials["b"].diffuse_map == Path("c.png")
    assert notes["Tf"].startswith("m.mtl:6: Tf ignored: ")


def test_spectral_colour_is_a_note_and_keeps_the_default():
    mat, warnings = one("newmtl m\nKd spectral k.rfl 1.0\n")
    assert mat.diffuse == Material(name="m").diffuse
    assert warnings == ("m.mtl:2: Kd spectral ignored: spectral curves are not supported",)


def test_comments_blank_lines_and_crlf():
    mat, _ = one("# header\r\n\r\nnewmtl m  # trailing\r\nKd 1 0 0 # red\r\n")
    assert mat.diffuse == (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "text, line, needle",
    [
        ("Kd 1 0 0\n", 1, "Kd before any newmtl"),
        ("newmtl m\nKd 1 0\n", 2, "Kd: expected r g b (or one number for all three), got 2 numbers"),
        ("newmtl m\nKd 1 x 0\n", 2, "Kd: expected a number, got 'x'"),
        ("newmtl m\nKd 1 -1 0\n", 2, "Kd: expected numbers >= 0"),
        ("newmtl m\nKs inf 0 0\n", 2, "expected a finite number"),
        ("newmtl m\nNs\n", 2, "Ns: expected 1 number, got 0"),
        ("newmtl m\nNs shiny\n", 2, "Ns: expected a number, got 'shiny'"),
        ("newmtl m\nd 1.5\n", 2, "d: expected a number in [0, 1], got 1.5"),
        ("newmtl m\nTr -0.1\n", 2, "Tr: expected a number in [0, 1]"),
        ("newmtl m\nNi 0\n", 2, "Ni: expected a number > 0"),
        ("newmtl m\nillum 11\n", 2, "illum: expected an integer in 0..10, got 11"),
        ("newmtl m\nillum 2.5\n", 2, "illum: expected an integer in 0..10, got '2.5'"),
        ("newmtl m\nbogus 1\n", 2, "unknown statement 'bogus'"),
        ("newmtl\n", 1, "newmtl: expected a material name"),
        ("newmtl m\n\nnewmtl m\n", 3, "material 'm' defined twice (first on line 1)"),
    ],
)
def test_bad_lines(text, line, needle):
    errors = mtl_errors(text)
    assert len(errors) == 1, errors
    assert errors[0].startswith(f"m.mtl:{line}: "), errors
    assert needle in errors[0], errors


def test_bad_lines_are_collected():
    errors = mtl_errors("newmtl m\nKd x\nNs y\nillum 99\nKa 1 1\n")
    assert [e.split(": ", 1)[0] for e in errors] == ["m.mtl:2", "m.mtl:3", "m.mtl:4", "m.mtl:5"]
    errors = mtl_errors("newmtl m\n" + "Kd q\n" * 30)
    assert len(errors) == MAX_ERRORS + 1 and errors[-1] == f"m.mtl: ... and {30 - MAX_ERRORS} more bad lines"


def test_read_mtl_names_the_file(tmp_path):
    p = tmp_path / "bad.mtl"
    p.write_text("newmtl m\nKd 1\nillum x\n")
    with pytest.raises(SceneError) as info:
        read_mtl(p, strict=True)
    assert info.value.errors == [f"{p}:3: illum: expected an integer in 0..10, got 'x'"]
    with pytest.raises(FileNotFoundError):
        read_mtl(tmp_path / "missing.mtl")
    with pytest.raises(SceneError, match="is a directory"):
        read_mtl(tmp_path)
    assert read_mtl(p).warnings == (f"{p}: skipped 1 statement with a bad value: illum (at line 3); "
                                    "each material keeps its earlier value for it, or the default",)


def test_latin1_names(tmp_path):
    p = tmp_path / "l1.mtl"
    p.write_bytes(b"newmtl caf\xe9\nKd 1 1 1\n")
    assert list(read_mtl(p).materials) == ["caf\u00e9"]


def test_a_line_over_the_limit_is_an_error_naming_it(tmp_path):
    from rasterizer.scene.wavefront import MAX_LINE_BYTES

    p = tmp_path / "long.mtl"
    p.write_text("newmtl a\nKd 1 0 0\nnewmtl " + "b" * MAX_LINE_BYTES + "\nKd x\n")
    with pytest.raises(SceneError) as info:
        read_mtl(p, strict=True)
    first, second = info.value.errors
    assert first.startswith(f"{p}:3: line of {MAX_LINE_BYTES + 7} bytes, over the limit of {MAX_LINE_BYTES} bytes")
    assert len(first) < 300 and second.startswith(f"{p}:4: Kd: expected a number")
