"""Image output: range mapping, sRGB/gamma curves, quantization, dithering, atomic writes."""

from __future__ import annotations

import os

import numpy as np
import pytest
from PIL import Image

from rasterizer.image.encode import srgb_decode, srgb_encode, to_display
from rasterizer.image.quantize import bayer_matrix, to_uint8, to_uint16
from rasterizer.image.write import OutputError, write_image
from rasterizer.result import Result
from rasterizer.scene.schema import OutputSettings

LINEAR = OutputSettings(encoding="linear")


# --------------------------------------------------------------------------- sRGB


def test_srgb_endpoints():
    assert srgb_encode(0.0) == 0.0
    assert srgb_encode(1.0) == pytest.approx(1.0, abs=1e-12)
    assert srgb_decode(0.0) == 0.0
    assert srgb_decode(1.0) == pytest.approx(1.0, abs=1e-12)


def test_srgb_known_values():
    # Linear 0.5 is sRGB ~0.7354, linear 0.2140 is sRGB ~0.5 (IEC 61966-2-1).
    assert srgb_encode(0.5) == pytest.approx(0.735357, abs=1e-6)
    assert srgb_decode(0.5) == pytest.approx(0.214041, abs=1e-6)
    assert srgb_encode(0.001) == pytest.approx(0.01292, abs=1e-12)


def test_srgb_continuous_at_knee():
    knee = 0.0031308
    below = srgb_encode(np.nextafter(knee, 0.0))
    at = srgb_encode(knee)
    assert abs(at - below) < 1e-7
    # Both pieces agree at the knee to the precision the standard's constants allow.
    assert 12.92 * knee == pytest.approx(1.055 * knee ** (1 / 2.4) - 0.055, abs=1e-7)
    # Decode is continuous at the encoded knee too.
    assert abs(srgb_decode(0.04045) - srgb_decode(np.nextafter(0.04045, 1.0))) < 1e-7


def test_srgb_monotone():
    x = np.linspace(0.0, 1.0, 100001)
    assert np.all(np.diff(srgb_encode(x)) > 0)


def test_srgb_round_trip():
    x = np.concatenate([np.linspace(0.0, 1.0, 10001), np.geomspace(1e-8, 1.0, 1000)])
    assert np.allclose(srgb_decode(srgb_encode(x)), x, rtol=1e-12, atol=1e-12)
    y = np.linspace(0.0, 1.0, 10001)
    assert np.allclose(srgb_encode(srgb_decode(y)), y, rtol=1e-12, atol=1e-12)


def test_gamma_and_linear_encoding():
    rgb = np.full((2, 2, 3), 0.25)
    assert np.allclose(to_display(rgb, OutputSettings(encoding="gamma", gamma=2.0)), 0.5)
    assert np.allclose(to_display(rgb, LINEAR), 0.25)
    assert np.allclose(to_display(rgb, OutputSettings()), srgb_encode(0.25))


# --------------------------------------------------------------------------- range


def test_clamp():
    rgb = np.array([[[-1.0, 0.5, 3.0]]])
    assert to_display(rgb, LINEAR).tolist() == [[[0.0, 0.5, 1.0]]]


def test_normalize_divides_by_maximum():
    rgb = np.array([[[0.5, 1.0, 4.0], [2.0, 0.0, 1.0]]])
    out = to_display(rgb, OutputSettings(encoding="linear", range="normalize"))
    assert np.allclose(out, rgb / 4.0)
    assert out.max() == 1.0


def test_normalize_leaves_dim_image_scaled_up_and_black_alone():
    dim = np.full((3, 3, 3), 0.25)
    assert np.allclose(to_display(dim, OutputSettings(encoding="linear", range="normalize")), 1.0)
    black = np.zeros((3, 3, 3))
    out = to_display(black, OutputSettings(encoding="linear", range="normalize"))
    assert np.all(out == 0.0) and np.all(np.isfinite(out))


def test_nan_becomes_zero():
    rgb = np.array([[[np.nan, 0.5, np.nan], [1.0, np.nan, 0.25]]])
    for rng in ("clamp", "normalize"):
        for enc in ("srgb", "gamma", "linear"):
            out = to_display(rgb, OutputSettings(encoding=enc, range=rng))
            assert np.all(np.isfinite(out))
            assert out[0, 0, 0] == 0.0 and out[0, 0, 2] == 0.0 and out[0, 1, 1] == 0.0
    assert to_uint8(np.full((1, 1, 3), np.nan)).tolist() == [[[0, 0, 0]]]


def test_infinity_does_not_blacken_normalized_image():
    rgb = np.array([[[np.inf, 0.5, 1.0]]])
    out = to_display(rgb, OutputSettings(encoding="linear", range="normalize"))
    assert out.tolist() == [[[1.0, 0.5, 1.0]]]


def test_to_display_does_not_modify_input():
    rgb = np.array([[[np.nan, 2.0, 0.5]]])
    before = rgb.copy()
    to_display(rgb, OutputSettings(range="normalize"))
    assert np.array_equal(rgb, before, equal_nan=True)


def test_to_display_shape_and_dtype():
    out = to_display(np.zeros((4, 5, 3), dtype=np.float32), OutputSettings())
    assert out.shape == (4, 5, 3) and out.dtype == np.float64


# --------------------------------------------------------------------------- quantize


def test_round_to_nearest():
    x = np.array([[[0.0, 1.0, 0.5]], [[0.5 / 255, 0.49 / 255, 254.5 / 255]]])
    q = to_uint8(x)
    assert q.dtype == np.uint8
    assert q.tolist() == [[[0, 255, 128]], [[1, 0, 255]]]


def test_uint16():
    x = np.array([[[0.0, 1.0, 0.5]]])
    q = to_uint16(x)
    assert q.dtype == np.uint16
    assert q.tolist() == [[[0, 65535, 32768]]]
    qd = to_uint16(np.full((16, 16, 3), 0.3), dither=True)
    assert qd.dtype == np.uint16
    assert abs(qd.mean() - 0.3 * 65535) < 0.1


def test_bayer_matrix_is_a_permutation():
    m = bayer_matrix(8)
    assert sorted(m.ravel().tolist()) == list(range(64))
    assert bayer_matrix(2).tolist() == [[0, 2], [3, 1]]


def test_dither_deterministic():
    rng = np.random.default_rng(1)
    x = rng.random((37, 53, 3))
    a = to_uint8(x, dither=True)
    b = to_uint8(x.copy(), dither=True)
    assert np.array_equal(a, b)


def test_dither_amplitude_one_step():
    x = np.random.default_rng(2).random((40, 40, 3))
    q = to_uint8(x, dither=True).astype(np.float64)
    assert np.all(np.abs(q - x * 255) <= 1.0)


def test_dither_preserves_mean_on_flat_ramp():
    # A ramp of flat 8x8 tiles, one value per tile: the Bayer thresholds are
    # evenly spaced, so each tile's mean is its value within 1/128 step.
    values = np.linspace(0.1, 0.9, 97)
    img = np.repeat(np.repeat(values[None, :, None], 8, axis=0), 8, axis=1)
    img = np.repeat(img, 3, axis=2)
    q = to_uint8(img, dither=True).astype(np.float64)
    tile_means = q.reshape(8, 97, 8, 3).mean(axis=(0, 2, 3))
    assert np.max(np.abs(tile_means - values * 255)) <= 1 / 128 + 1e-9
    # Without dithering the error is up to half a step.
    plain = to_uint8(img).astype(np.float64).reshape(8, 97, 8, 3).mean(axis=(0, 2, 3))
    assert np.max(np.abs(plain - values * 255)) > 0.25


def test_dither_mean_on_unaligned_flat_image():
    for v in (0.2, 0.3337, 0.71):
        q = to_uint8(np.full((37, 53, 3), v), dither=True).astype(np.float64)
        assert abs(q.mean() - v * 255) < 0.1


def test_dither_keeps_endpoints():
    assert np.all(to_uint8(np.zeros((9, 9, 3)), dither=True) == 0)
    assert np.all(to_uint8(np.ones((9, 9, 3)), dither=True) == 255)


# --------------------------------------------------------------------------- write


def _ramp(h=6, w=10):
    x = np.linspace(0.0, 1.0, w)
    return np.broadcast_to(x[None, :, None], (h, w, 3)).copy()


def test_write_png_round_trip(tmp_path):
    rgb = _ramp()
    path = tmp_path / "out.png"
    write_image(path, rgb, LINEAR, metadata={"Software": "rasterizer test", "Scene": "ramp é"})
    with Image.open(path) as img:
        assert img.size == (10, 6) and img.mode == "RGB"
        assert img.text["Software"] == "rasterizer test"
        assert img.text["Scene"] == "ramp é"
        px = np.asarray(img)
    assert np.array_equal(px, to_uint8(rgb))
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"]


def test_write_png_applies_output_settings(tmp_path):
    rgb = np.full((2, 2, 3), 0.5)
    path = tmp_path / "s.png"
    write_image(path, rgb, OutputSettings())
    with Image.open(path) as img:
        assert np.asarray(img)[0, 0, 0] == int(np.floor(srgb_encode(0.5) * 255 + 0.5))


def test_write_npy_is_linear_float32(tmp_path):
    rgb = _ramp() * 5.0
    path = tmp_path / "out.npy"
    write_image(path, rgb, OutputSettings())
    back = np.load(path)
    assert back.dtype == np.float32 and back.shape == rgb.shape
    assert np.allclose(back, rgb)


def test_written_file_has_normal_permissions(tmp_path):
    path = tmp_path / "p.png"
    write_image(path, _ramp(), OutputSettings())
    umask = os.umask(0)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~umask)


def test_unsupported_extension(tmp_path):
    with pytest.raises(OutputError, match=r"unsupported output format '\.jpg'; use \.png, \.npy or \.pfm"):
        write_image(tmp_path / "out.jpg", _ramp(), OutputSettings())
    assert list(tmp_path.iterdir()) == []


def test_missing_directory(tmp_path):
    target = tmp_path / "nope" / "out.png"
    with pytest.raises(OutputError, match="nope"):
        write_image(target, _ramp(), OutputSettings())


def test_output_under_a_regular_file_is_an_output_error(tmp_path):
    """A parent that is a file cannot hold the output, even for root (CI runs as root,
    so a permission-based test could not fail there)."""
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(OutputError, match="file"):
        write_image(blocker / "out.png", _ramp(), OutputSettings())
    assert blocker.read_text() == "not a directory"


def test_failed_write_leaves_existing_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "keep.png"
    write_image(path, _ramp(), OutputSettings())
    good = path.read_bytes()

    def broken_save(self, fp, *args, **kwargs):
        fp.write(b"\x89PNG half")  # a partial write, then a failure
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    with pytest.raises(OutputError, match="No space left"):
        write_image(path, np.zeros((6, 10, 3)), OutputSettings())
    assert path.read_bytes() == good
    assert [p.name for p in tmp_path.iterdir()] == ["keep.png"]


def test_interrupted_write_leaves_no_temp(tmp_path, monkeypatch):
    def interrupted_save(self, fp, *args, **kwargs):
        fp.write(b"\x89PNG")
        raise KeyboardInterrupt

    monkeypatch.setattr(Image.Image, "save", interrupted_save)
    with pytest.raises(KeyboardInterrupt):
        write_image(tmp_path / "x.png", _ramp(), OutputSettings())
    assert list(tmp_path.iterdir()) == []


def test_failed_16bit_write_leaves_existing_file(tmp_path, monkeypatch):
    import rasterizer.image.png as png

    path = tmp_path / "keep.png"
    out16 = OutputSettings(bits=16)
    write_image(path, _ramp(), out16)
    good = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(png, "encode_png", broken)
    with pytest.raises(OutputError, match="No space left"):
        write_image(path, np.zeros((6, 10, 3)), out16)
    assert path.read_bytes() == good
    assert [p.name for p in tmp_path.iterdir()] == ["keep.png"]


def test_bits_only_change_png_depth(tmp_path):
    rgb = _ramp()
    write_image(tmp_path / "a.png", rgb, OutputSettings(bits=8))
    write_image(tmp_path / "b.png", rgb, OutputSettings(bits=16))
    with Image.open(tmp_path / "a.png") as a, Image.open(tmp_path / "b.png") as b:
        assert a.size == b.size == (10, 6)
        # The 16-bit file's high bytes are the 8-bit codes to within one step.
        assert np.max(np.abs(np.asarray(a).astype(int) - np.asarray(b).astype(int))) <= 1
    assert (tmp_path / "b.png").read_bytes()[24] == 16 and (tmp_path / "a.png").read_bytes()[24] == 8


def test_bad_shape_rejected(tmp_path):
    with pytest.raises(ValueError):
        write_image(tmp_path / "x.png", np.zeros((4, 4)), OutputSettings())


# --------------------------------------------------------------------------- Result


def _result(output=OutputSettings()):
    rgb = _ramp(4, 8)
    return Result(
        rgb=rgb,
        depth=np.full((4, 8), np.inf),
        face=np.full((4, 8), -1),
        stats={"time": {"render": 0.1}},
        output=output,
    )


def test_result_to_uint8_and_repr_png():
    import io

    r = _result(LINEAR)
    assert np.array_equal(r.to_uint8(), to_uint8(r.rgb))
    png = r._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    with Image.open(io.BytesIO(png)) as img:
        assert img.size == (8, 4)
        assert np.array_equal(np.asarray(img), r.to_uint8())
    assert "8x4" in repr(r)


def test_result_save(tmp_path):
    r = _result()
    r.save(tmp_path / "r.png", metadata={"k": "v"})
    with Image.open(tmp_path / "r.png") as img:
        assert img.size == (8, 4) and img.text["k"] == "v"
    r.save(tmp_path / "r.npy")
    assert np.allclose(np.load(tmp_path / "r.npy"), r.rgb)


def test_result_default_output():
    r = Result(rgb=np.zeros((1, 1, 3)), depth=np.full((1, 1), np.inf), face=np.full((1, 1), -1), stats={})
    assert r.output == OutputSettings()
