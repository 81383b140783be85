"""The image pipeline (seed 000_6513f72eb49251f1.txt: tone reproduction, dither,
gamma; seed 003_86b2427b9f1716a8.txt: clip or normalize): exposure, the
Reinhard curve, noise dither, 16-bit PNG, PFM, AOVs, the scene hash and the
PNG metadata chunks."""

from __future__ import annotations

import io
import json
import struct
import textwrap
import zlib

import numpy as np
import pytest
from PIL import Image

import rasterizer as rz
from rasterizer.image.aovs import aov_path, depth_to_uint16, face_colors, normal_to_uint8
from rasterizer.image.encode import to_display
from rasterizer.image.pfm import PFMError, parse_pfm, pfm_bytes, read_pfm
from rasterizer.image.png import PNGError, decode_png, encode_png, read_png
from rasterizer.image.quantize import noise_thresholds, to_uint8, to_uint16
from rasterizer.image.tone import apply_exposure, reinhard, tone_reproduce
from rasterizer.image.write import write_image
from rasterizer.result import Result
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.scene.digest import canonical_json, scene_hash
from rasterizer.scene.schema import OutputSettings
from rasterizer.shading.aov import AOV_NAMES, aov_names, pixel_normals

LINEAR = OutputSettings(encoding="linear")


# --------------------------------------------------------------------------- tone


def test_reinhard_closed_form():
    x = np.concatenate([np.linspace(0.0, 10.0, 1001), np.geomspace(1e-9, 1e9, 200)])
    assert np.array_equal(reinhard(x), x / (1.0 + x))
    assert reinhard(0.0) == 0.0
    assert reinhard(1.0) == 0.5
    assert reinhard(3.0) == 0.75


def test_reinhard_monotone_and_bounded():
    x = np.linspace(0.0, 1000.0, 100001)
    y = reinhard(x)
    assert np.all(np.diff(y) > 0)
    assert np.all((y >= 0.0) & (y < 1.0))
    # Slope 1 at the origin: dim values are nearly unchanged.
    assert reinhard(1e-6) == pytest.approx(1e-6, rel=1e-5)


def test_reinhard_edge_values():
    y = reinhard(np.array([np.inf, -1.0, -0.5, np.nan]))
    assert y[0] == 1.0 and y[1] == 0.0 and y[2] == 0.0 and np.isnan(y[3])


def test_exposure_plus_one_doubles_linear_values():
    rng = np.random.default_rng(3)
    rgb = rng.random((5, 7, 3)) * 4.0
    assert np.array_equal(apply_exposure(rgb, 1.0), rgb * 2.0)
    assert np.array_equal(apply_exposure(rgb, -1.0), rgb / 2.0)
    assert np.array_equal(apply_exposure(rgb, 0.0), rgb)
    # Through the display path (linear, clamp): values below 1/2 double.
    low = rgb / 10.0
    assert np.array_equal(to_display(low, OutputSettings(encoding="linear", exposure=1.0)), low * 2.0)


def test_exposure_then_tone_then_range():
    rgb = np.array([[[0.25, 1.0, 8.0]]])
    out = to_display(rgb, OutputSettings(encoding="linear", exposure=2.0, tone="reinhard"))
    x = rgb * 4.0
    assert np.allclose(out, x / (1.0 + x), rtol=0, atol=1e-15)
    # Without the curve the highlights clip; with it they stay apart.
    clipped = to_uint8(to_display(np.array([[[2.0, 4.0, 8.0]]]), LINEAR))
    toned = to_uint8(to_display(np.array([[[2.0, 4.0, 8.0]]]), OutputSettings(encoding="linear", tone="reinhard")))
    assert clipped.tolist() == [[[255, 255, 255]]]
    assert len(set(toned.ravel().tolist())) == 3


def test_tone_does_not_modify_input_and_defaults_are_identity():
    rgb = np.array([[[np.nan, 2.0, 0.5]]])
    before = rgb.copy()
    tone_reproduce(rgb, 1.5, "reinhard")
    assert np.array_equal(rgb, before, equal_nan=True)
    plain = np.random.default_rng(0).random((3, 3, 3))
    assert np.array_equal(to_display(plain, OutputSettings()), to_display(plain, OutputSettings(exposure=0.0, tone="none")))
    with pytest.raises(ValueError):
        tone_reproduce(plain, 0.0, "filmic")


# --------------------------------------------------------------------------- noise dither


def test_noise_dither_is_deterministic():
    x = np.random.default_rng(5).random((41, 29, 3))
    a = to_uint8(x, dither="noise", seed=7)
    b = to_uint8(x.copy(), dither="noise", seed=7)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, to_uint8(x, dither="noise", seed=8))
    # The default seed is 0.
    assert np.array_equal(to_uint8(x, dither="noise"), to_uint8(x, dither="noise", seed=0))


@pytest.mark.parametrize("v", [0.1, 0.2, 0.3337, 0.5, 0.71, 0.999])
def test_noise_dither_preserves_mean_on_flat_field(v):
    q = to_uint8(np.full((128, 128, 3), v), dither="noise", seed=1).astype(np.float64)
    # Standard deviation of the mean is <= 0.5 / 128 step; allow 0.02 step.
    assert abs(q.mean() - v * 255) < 0.02
    # Each pixel is one of the two neighbouring codes.
    assert set(np.unique(q).tolist()) <= {np.floor(v * 255), np.floor(v * 255) + 1}
    q16 = to_uint16(np.full((128, 128, 3), v), dither="noise", seed=1).astype(np.float64)
    assert abs(q16.mean() - v * 65535) < 0.02


def test_noise_dither_amplitude_endpoints_and_grey():
    x = np.random.default_rng(2).random((40, 40, 3))
    q = to_uint8(x, dither="noise", seed=3).astype(np.float64)
    assert np.all(np.abs(q - x * 255) <= 1.0)
    assert np.all(to_uint8(np.zeros((9, 9, 3)), dither="noise") == 0)
    assert np.all(to_uint8(np.ones((9, 9, 3)), dither="noise") == 255)
    grey = to_uint8(np.full((16, 16, 3), 0.4), dither="noise", seed=4)
    assert np.array_equal(grey[..., 0], grey[..., 1]) and np.array_equal(grey[..., 1], grey[..., 2])
    t = noise_thresholds((16, 16, 3), 4)
    assert t.shape == (16, 16, 1) and np.all((t >= 0) & (t < 1))


def test_dither_values_accepted():
    x = np.random.default_rng(6).random((17, 19, 3))
    assert np.array_equal(to_uint8(x, dither=True), to_uint8(x, dither="ordered"))
    assert np.array_equal(to_uint8(x, dither=False), to_uint8(x))
    with pytest.raises(ValueError):
        to_uint8(x, dither="blue-noise")


def test_noise_dither_through_output_settings(tmp_path):
    rgb = np.full((32, 32, 3), 0.3)
    out = OutputSettings(encoding="linear", dither="noise", dither_seed=11)
    path = tmp_path / "n.png"
    write_image(path, rgb, out)
    with Image.open(path) as img:
        px = np.asarray(img)
    assert np.array_equal(px, to_uint8(to_display(rgb, out), dither="noise", seed=11))
    first = path.read_bytes()
    write_image(path, rgb, out)
    assert path.read_bytes() == first  # same input, same bytes


# --------------------------------------------------------------------------- PNG


def _ramp16(h=5, w=9):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x / (w - 1), y / (h - 1), (x + y) / (w + h - 2)], axis=-1)


def test_16bit_png_round_trip(tmp_path):
    rgb = _ramp16()
    out = OutputSettings(encoding="linear", bits=16)
    path = tmp_path / "r16.png"
    write_image(path, rgb, out, metadata={"Software": "t", "Scene": "é €"})
    px, text = read_png(path)
    assert px.dtype == np.uint16 and px.shape == (5, 9, 3)
    assert np.array_equal(px, to_uint16(rgb))
    assert px.max() == 65535 and px.min() == 0
    assert text == {"Software": "t", "Scene": "é €"}
    # Pillow, an independent reader, sees the same image (it keeps the high byte).
    with Image.open(path) as img:
        assert img.size == (9, 5)
        assert np.array_equal(np.asarray(img), (px >> 8).astype(np.uint8))
        assert img.text["Scene"] == "é €"
    # Really 16 bits: bit depth 16 in IHDR, and values an 8-bit PNG cannot hold.
    assert path.read_bytes()[24] == 16
    assert np.any(px % 257 != 0)


def test_16bit_png_of_result_and_greyscale(tmp_path):
    r = Result(rgb=_ramp16(), depth=np.zeros((5, 9)), face=np.zeros((5, 9), dtype=int),
               output=OutputSettings(bits=16))  # fmt: skip
    r.save(tmp_path / "x.png")
    px, _ = read_png(tmp_path / "x.png")
    assert np.array_equal(px, r.to_uint16())
    grey = (np.arange(35, dtype=np.uint16).reshape(5, 7) * 1871).astype(np.uint16)
    with Image.open(io.BytesIO(encode_png(grey))) as img:
        assert img.mode == "I;16"
        assert np.array_equal(np.asarray(img).astype(np.uint16), grey)


def test_png_decoder_reads_pillow_files():
    rng = np.random.default_rng(0)
    a = (rng.random((23, 31, 3)) * 255).astype(np.uint8)
    a[:10] = np.arange(31, dtype=np.uint8)[None, :, None] * 8
    for mode, arr in (("RGB", a), ("L", a[..., 0]), ("RGBA", np.dstack([a, a[..., :1]]))):
        buf = io.BytesIO()
        Image.fromarray(arr, mode=mode).save(buf, format="PNG")
        px, _ = decode_png(buf.getvalue())
        assert np.array_equal(px, arr), mode


def _filter_row(kind, raw, prev, bpp):
    # The PNG specification's filters, written out byte by byte.
    out = bytearray()
    for i, x in enumerate(raw):
        a = raw[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if kind == 0:
            pred = 0
        elif kind == 1:
            pred = a
        elif kind == 2:
            pred = b
        elif kind == 3:
            pred = (a + b) // 2
        else:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
        out.append((x - pred) % 256)
    return bytes(out)


def test_png_decoder_all_filter_types():
    rng = np.random.default_rng(9)
    img = (rng.random((10, 6, 3)) * 65535).astype(np.uint16)
    raw = img.astype(">u2").tobytes()
    stride, bpp = 6 * 6, 6
    rows = [raw[y * stride : (y + 1) * stride] for y in range(10)]
    data = b""
    prev = bytes(stride)
    for y, row in enumerate(rows):
        data += bytes([y % 5]) + _filter_row(y % 5, row, prev, bpp)
        prev = row

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", 6, 10, 16, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(data))
        + chunk(b"IEND", b"")
    )
    px, _ = decode_png(png)
    assert np.array_equal(px, img)
    with pytest.raises(PNGError, match="CRC"):
        decode_png(png[:40] + bytes([png[40] ^ 1]) + png[41:])


# --------------------------------------------------------------------------- PFM


def _asymmetric(h=3, w=5):
    rng = np.random.default_rng(4)
    img = rng.standard_normal((h, w, 3)).astype(np.float32) * 10
    img[0] = 1.0  # top row distinct from the rest
    img[-1, 0] = [np.nan, np.inf, -np.inf]
    img[1, 1] = [-0.0, 1e-40, 3.4e38]  # signed zero, a subnormal, near max
    return img


def test_pfm_round_trip_bit_exact(tmp_path):
    img = _asymmetric()
    path = tmp_path / "a.pfm"
    write_image(path, img, OutputSettings(range="normalize", exposure=3.0))  # display settings do not apply
    back = read_pfm(path)
    assert back.dtype == np.float32 and back.shape == (3, 5, 3)
    assert back.tobytes() == img.tobytes()


def test_pfm_layout_header_and_bottom_to_top_rows(tmp_path):
    img = _asymmetric()
    data = pfm_bytes(img)
    header = b"PF\n5 3\n-1.0\n"
    assert data.startswith(header)
    body = data[len(header) :]
    assert len(body) == 3 * 5 * 3 * 4
    rows = np.frombuffer(body, dtype="<f4").reshape(3, 5, 3)
    # The file's first row is the image's bottom row; its last the top.
    assert rows[0].tobytes() == img[-1].tobytes()
    assert rows[-1].tobytes() == img[0].tobytes()
    assert np.all(rows[-1] == 1.0)


def test_pfm_greyscale_big_endian_and_errors():
    grey = np.arange(12, dtype=np.float32).reshape(3, 4)
    data = pfm_bytes(grey)
    assert data.startswith(b"Pf\n4 3\n-1.0\n")
    assert np.array_equal(parse_pfm(data), grey)
    # A big-endian file (positive scale) written by another tool.
    be = b"Pf\n4 3\n1.0\n" + np.ascontiguousarray(grey[::-1], dtype=">f4").tobytes()
    assert np.array_equal(parse_pfm(be), grey)
    with pytest.raises(PFMError):
        parse_pfm(data[:-1])
    with pytest.raises(PFMError):
        parse_pfm(b"P6\n4 3\n255\n")


def test_result_save_pfm(tmp_path):
    r = Result(rgb=_ramp16() * 7.0, depth=np.zeros((5, 9)), face=np.zeros((5, 9), dtype=int))
    r.save(tmp_path / "r.pfm")
    assert read_pfm(tmp_path / "r.pfm").tobytes() == r.rgb.astype(np.float32).tobytes()


# --------------------------------------------------------------------------- AOVs

SPHERE = {
    "render": {"width": 33, "height": 31, "backend": "numpy", "background": [0, 0, 0]},
    "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0]},
    "lights": [{"type": "directional", "direction": [0, 0, -1]}],
    "objects": [{"mesh": "sphere", "subdivisions": 3}],
}


@pytest.fixture(scope="module")
def sphere_result():
    return rz.render(scene_from_dict(SPHERE), aovs=("normal",))


def test_normal_aov_of_a_sphere_faces_the_camera(sphere_result):
    r = sphere_result
    n = r.normal
    assert n.shape == (31, 33, 3) and n.dtype == np.float64
    covered = r.face >= 0
    assert covered[15, 16] and not covered[0, 0]
    # View space looks down -z: the centre of a sphere facing the camera has n_z > 0.
    assert n[15, 16, 2] > 0.95
    assert np.allclose(np.linalg.norm(n[covered], axis=-1), 1.0)
    assert np.all(n[~covered] == 0.0)
    # Left half points left, top half points up (row 0 is the top).
    assert covered[15, 10] and covered[15, 22] and covered[9, 16] and covered[21, 16]
    assert n[15, 10, 0] < 0 < n[15, 22, 0]
    assert n[9, 16, 1] > 0 > n[21, 16, 1]


def test_normal_is_only_computed_when_requested(sphere_result):
    plain = rz.render(scene_from_dict(SPHERE))
    assert plain.normal is None
    assert np.array_equal(plain.rgb, sphere_result.rgb)
    assert np.array_equal(plain.face, sphere_result.face)
    with pytest.raises(ValueError, match="normal"):
        plain.save_aovs("unused.png", ["normal"])
    with pytest.raises(ValueError, match="unknown AOV"):
        rz.render(scene_from_dict(SPHERE), aovs=("albedo",))


def test_normal_aov_with_supersampling():
    d = {**SPHERE, "render": {**SPHERE["render"], "samples": 2}}
    r = rz.render(scene_from_dict(d), aovs="normal")
    assert r.normal.shape == (31, 33, 3)
    assert r.normal[15, 16, 2] > 0.95
    assert np.array_equal(r.normal[..., 2] != 0, r.face >= 0)


def test_normal_aov_with_the_abuffer():
    # Opaque: the A-buffer's nearest fragment is the z-buffer's, normals too.
    a = rz.render(scene_from_dict(SPHERE), aovs="normal", visibility="abuffer")
    z = rz.render(scene_from_dict(SPHERE), aovs="normal", visibility="zbuffer")
    assert a.stats["visibility"] == "abuffer"
    assert np.array_equal(a.face, z.face)
    assert np.allclose(a.normal, z.normal, rtol=0, atol=1e-12)
    # Transparent: the normal is the nearest surface's, wherever a face is.
    glass = {**SPHERE, "materials": {"glass": {"opacity": 0.5}}}
    glass["objects"] = [{"mesh": "sphere", "subdivisions": 3, "material": "glass"}]
    t = rz.render(scene_from_dict(glass), aovs="normal")
    assert t.stats["visibility"] == "abuffer"
    covered = t.face >= 0
    assert np.array_equal(np.any(t.normal != 0, axis=-1), covered)
    assert np.allclose(np.linalg.norm(t.normal[covered], axis=-1), 1.0)
    assert t.normal[15, 16, 2] > 0.95


def test_pixel_normals_interpolate_and_renormalize():
    triangles = np.array([[0, 1, 2], [3, 4, 5]])
    normals = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0], [-1.0, 0, 0], [0, 0, 0]])
    tri = np.array([[0, 1, -1]])
    bary = np.array([[[1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0.0], [0, 0, 0]]])
    n = pixel_normals(tri, bary, triangles, normals)
    assert np.allclose(n[0, 0], np.full(3, 1 / np.sqrt(3)))
    assert np.all(n[0, 1] == 0.0)  # opposite normals cancel: zero stays zero, no NaN
    assert np.all(n[0, 2] == 0.0)  # empty


def test_aov_names():
    assert aov_names("depth, normal,depth") == ("depth", "normal")
    assert aov_names(None) == () and aov_names(()) == ()
    assert AOV_NAMES == ("depth", "normal", "face")
    with pytest.raises(ValueError):
        aov_names(["Depth"])


def test_depth_mapping():
    d = np.array([[0.2, 0.4, np.inf], [0.6, 0.3, np.inf]])
    q = depth_to_uint16(d)
    assert q.dtype == np.uint16
    assert q.tolist() == [[0, 32768, 65535], [65535, 16384, 65535]]
    assert np.all(depth_to_uint16(np.full((2, 2), 0.5)) == 0)
    assert np.all(depth_to_uint16(np.full((2, 2), np.inf)) == 65535)


def test_normal_and_face_mappings():
    n = np.array([[[0.0, 0.0, 1.0], [-1.0, 1.0, 0.0], [0.0, 0.0, 0.0]]])
    assert normal_to_uint8(n).tolist() == [[[128, 128, 255], [0, 255, 128], [0, 0, 0]]]
    f = np.array([[0, 1, 2, -1], [2, 1, 0, 7]])
    c = face_colors(f)
    assert c.dtype == np.uint8 and c.shape == (2, 4, 3)
    assert np.all(c[0, 3] == 0)  # empty is black
    assert np.all(c[f >= 0].max(axis=-1) >= 48)  # no face is black
    assert np.array_equal(c[0, 0], c[1, 2]) and np.array_equal(c[0, 2], c[1, 0])
    assert len({tuple(x) for x in c[0, :3]}) == 3
    # Deterministic: a face's colour does not depend on the others present.
    assert np.array_equal(face_colors(np.array([[7]]))[0, 0], c[1, 3])


def test_save_aovs_png_files(sphere_result, tmp_path):
    r = sphere_result
    base = tmp_path / "out.png"
    r.save(base)
    paths = r.save_aovs(base, ["depth", "normal", "face"])
    assert paths == [tmp_path / "out.depth.png", tmp_path / "out.normal.png", tmp_path / "out.face.png"]
    assert aov_path(base, "depth") == paths[0]
    with Image.open(paths[0]) as img:
        assert img.mode == "I;16" and img.size == (33, 31)
        depth = np.asarray(img).astype(np.int64)
    covered = r.face >= 0
    assert np.all(depth[~covered] == 65535)
    assert depth[covered].min() == 0 and depth[covered].max() == 65535
    assert depth[15, 16] < depth[15, 10]  # the centre of the sphere is nearest: darkest
    with Image.open(paths[1]) as img:
        assert img.mode == "RGB" and img.size == (33, 31)
        normal = np.asarray(img)
    assert normal[15, 16, 2] > 240 and np.all(normal[0, 0] == 0)
    with Image.open(paths[2]) as img:
        assert img.mode == "RGB" and img.size == (33, 31)
        assert np.array_equal(np.asarray(img), face_colors(r.face))
        assert img.text["rasterizer-aov"] == "face"
        assert img.text["rasterizer-scene-hash"] == r.stats["scene_hash"]


def test_save_aovs_float_files(sphere_result, tmp_path):
    r = sphere_result
    paths = r.save_aovs(tmp_path / "out.npy", "depth,normal,face")
    depth, normal, face = (np.load(p) for p in paths)
    assert [p.name for p in paths] == ["out.depth.npy", "out.normal.npy", "out.face.npy"]
    assert depth.shape == (31, 33) and depth.dtype == np.float32
    assert np.array_equal(np.isinf(depth), r.face < 0)
    assert normal.shape == (31, 33, 3) and normal.dtype == np.float32
    assert np.allclose(normal, r.normal, atol=1e-7)
    assert face.shape == (31, 33) and face.dtype == np.int32 and np.array_equal(face, r.face)
    pfm = r.save_aovs(tmp_path / "out.pfm", ["normal", "depth"])
    assert read_pfm(pfm[0]).shape == (31, 33, 3) and read_pfm(pfm[1]).shape == (31, 33)


# --------------------------------------------------------------------------- scene hash, metadata

SCENE_TOML = """\
[render]
width = 16
height = 12
backend = "numpy"
output = { encoding = "srgb", dither = "noise", dither_seed = 3 }

[materials.red]
diffuse = [0.8, 0.1, 0.1]

[[lights]]
type = "point"
position = [1, 2, 3]

[[objects]]
mesh = "sphere"
material = "red"
"""


def _write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


def test_scene_hash_stable_across_loads(tmp_path):
    path = _write(tmp_path / "s.toml", SCENE_TOML)
    a, b = rz.load_scene(path), rz.load_scene(path)
    assert a is not b
    assert scene_hash(a) == scene_hash(b)
    assert len(scene_hash(a)) == 64 and int(scene_hash(a), 16) >= 0
    assert canonical_json(a) == canonical_json(b)
    # Where the file lives is not what it is.
    other = tmp_path / "elsewhere"
    other.mkdir()
    assert scene_hash(rz.load_scene(_write(other / "t.toml", SCENE_TOML))) == scene_hash(a)


@pytest.mark.parametrize(
    "old, new",
    [
        ("width = 16", "width = 17"),
        ("diffuse = [0.8, 0.1, 0.1]", "diffuse = [0.8, 0.1, 0.1000001]"),
        ("position = [1, 2, 3]", "position = [1, 2, -3]"),
        ("dither_seed = 3", "dither_seed = 4"),
        ('mesh = "sphere"', 'mesh = "cube"'),
    ],
)
def test_scene_hash_changes_with_a_value(tmp_path, old, new):
    base = scene_hash(rz.load_scene(_write(tmp_path / "a.toml", SCENE_TOML)))
    assert old in SCENE_TOML
    changed = scene_hash(rz.load_scene(_write(tmp_path / "b.toml", SCENE_TOML.replace(old, new))))
    assert changed != base


def test_scene_hash_of_inline_arrays_uses_their_bytes():
    def scene(positions):
        return scene_from_dict({"objects": [{"mesh": {"positions": positions, "faces": [[0, 1, 2]]}}]})

    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert scene_hash(scene(p)) == scene_hash(scene(p.copy()))
    assert scene_hash(scene(p)) == scene_hash(scene(p.tolist()))
    q = p.copy()
    q[2, 1] = np.nextafter(1.0, 2.0)
    assert scene_hash(scene(q)) != scene_hash(scene(p))


def test_scene_hash_follows_mesh_file_content(tmp_path):
    obj = tmp_path / "tri.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    toml = _write(tmp_path / "m.toml", '[[objects]]\nfile = "tri.obj"\n')
    first = scene_hash(rz.load_scene(toml))
    assert scene_hash(rz.load_scene(toml)) == first
    obj.write_text("v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n")
    assert scene_hash(rz.load_scene(toml)) != first


def test_render_stats_and_png_metadata_chunks(tmp_path):
    scene = rz.load_scene(_write(tmp_path / "s.toml", SCENE_TOML))
    r = rz.render(scene)
    assert r.stats["scene_hash"] == scene_hash(scene)
    out = tmp_path / "s.png"
    r.save(out)
    with Image.open(out) as img:
        text = dict(img.text)
    # Timings are left out by default: the same scene gives the same bytes.
    assert set(text) == {"rasterizer-scene-hash", "rasterizer-options", "Software"}
    again = tmp_path / "again.png"
    rz.render(scene).save(again)
    assert again.read_bytes() == out.read_bytes()
    r.save(out, timings=True)
    with Image.open(out) as img:
        text = dict(img.text)
    assert set(text) >= {"rasterizer-scene-hash", "rasterizer-options", "rasterizer-timings", "Software"}
    assert text["rasterizer-scene-hash"] == r.stats["scene_hash"]
    options = json.loads(text["rasterizer-options"])
    assert options["width"] == 16 and options["backend"] == "numpy"
    assert options["output"]["dither"] == "noise" and options["output"]["dither_seed"] == 3
    timings = json.loads(text["rasterizer-timings"])
    assert timings == pytest.approx(r.stats["time"]) and "render" in timings
    assert text["Software"].startswith("rasterizer ")


def test_render_overrides_change_the_stats_hash(tmp_path):
    scene = rz.load_scene(_write(tmp_path / "s.toml", SCENE_TOML))
    a = rz.render(scene)
    b = rz.render(scene, width=8)
    assert a.stats["scene_hash"] == scene_hash(scene)
    assert b.stats["scene_hash"] != a.stats["scene_hash"]


# --------------------------------------------------------------------------- scene keys


def test_output_keys_validate():
    out = scene_from_dict(
        {"render": {"output": {"exposure": -1.5, "tone": "reinhard", "bits": 16, "dither": "noise", "dither_seed": 9}}}
    ).render.output
    assert (out.exposure, out.tone, out.bits, out.dither, out.dither_seed) == (-1.5, "reinhard", 16, "noise", 9)
    assert scene_from_dict({"render": {"output": {"dither": True}}}).render.output.dither is True
    d = OutputSettings()
    assert (d.exposure, d.tone, d.bits, d.dither, d.dither_seed) == (0.0, "none", 8, False, 0)


@pytest.mark.parametrize(
    "output, needle",
    [
        ({"tone": "reinhart"}, "render.output.tone: expected one of 'none', 'reinhard', got 'reinhart'; did you mean 'reinhard'?"),
        ({"bits": 12}, "render.output.bits: expected 8 or 16, got 12"),
        ({"bits": 16.0}, "render.output.bits: expected 8 or 16, got 16.0"),
        ({"exposure": "1"}, "render.output.exposure: expected a number in [-64, 64], got the string '1'"),
        ({"exposure": float("nan")}, "render.output.exposure"),
        ({"dither": "nois"}, "did you mean 'noise'?"),
        ({"dither": 1}, "render.output.dither: expected true or false, got 1"),
        ({"dither_seed": -1, "dither": "noise"}, "render.output.dither_seed: expected an integer >= 0, got -1"),
        ({"dither_seed": 2}, "render.output.dither_seed: only used with dither = 'noise'"),
        ({"tonemap": "reinhard"}, "render.output.tonemap: unknown key"),
    ],
)
def test_output_key_errors(output, needle):
    with pytest.raises(SceneError) as info:
        scene_from_dict({"render": {"output": output}})
    assert needle in str(info.value)
