"""rasterizer.show: images side by side with titles, inline in Jupyter, a PNG elsewhere."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

import rasterizer
from rasterizer.image import sheet as contact
from rasterizer.image import show as show_module
from rasterizer.image.write import display_uint8
from rasterizer.scene.schema import OutputSettings


def _tile(colour, size=(12, 20)):
    return np.broadcast_to(np.array(colour, dtype=np.uint8), (*size, 3)).copy()


def _cell_origin(i, columns, cell_w, cell_h, strip):
    r, c = divmod(i, columns)
    return contact.GAP + r * (cell_h + strip + contact.GAP), contact.GAP + c * (cell_w + contact.GAP)


def test_exported_from_the_package():
    assert "show" in rasterizer.__all__
    assert rasterizer.show is show_module.show


def test_tiles_are_placed_in_a_row_with_their_pixels():
    tiles = [_tile((255, 0, 0)), _tile((0, 255, 0)), _tile((0, 0, 255))]
    pixels = show_module.sheet(tiles, ["r", "g", "b"])
    strip = pixels.shape[0] - 2 * contact.GAP - 12
    assert pixels.shape[1] == contact.GAP + 3 * (20 + contact.GAP)  # one row of three
    for i, t in enumerate(tiles):
        y0, x0 = _cell_origin(i, 3, 20, 12, strip)
        assert np.array_equal(pixels[y0:y0 + 12, x0:x0 + 20], t)


def test_titles_are_drawn_below_each_tile():
    tiles = [_tile((255, 255, 255)), _tile((255, 255, 255))]
    untitled = show_module.sheet(tiles, ["", ""])
    titled = show_module.sheet(tiles, ["kd = 0.4", ""])
    y0 = contact.GAP + 12
    # Text is dark on the white strip: only under the titled tile.
    first = titled[y0:, contact.GAP:contact.GAP + 20]
    second = titled[y0:, 2 * contact.GAP + 20:2 * contact.GAP + 40]
    assert first.min() < 128
    assert second.min() == 255
    assert untitled[y0:].min() == 255


def test_scale_enlarges_by_nearest_neighbour():
    tile = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3) * 10
    pixels = show_module.sheet([tile], [""], scale=4)
    g = contact.GAP
    block = pixels[g:g + 8, g:g + 12]
    assert np.array_equal(block, np.repeat(np.repeat(tile, 4, axis=0), 4, axis=1))
    with pytest.raises(ValueError, match="scale"):
        show_module.sheet([tile], [""], scale=0)


def test_float_images_are_encoded_as_render_encodes_them():
    rng = np.random.default_rng(3)
    rgb = rng.uniform(0, 1.5, (6, 7, 3))
    expected = display_uint8(rgb, OutputSettings())
    assert np.array_equal(show_module.as_uint8(rgb), expected)
    # A 2-D float map is grey; inf (an empty depth pixel) is black.
    depth = np.full((4, 5), np.inf)
    depth[1, 2] = 0.5
    grey = show_module.as_uint8(depth)
    assert grey.shape == (4, 5, 3)
    assert grey[0, 0].tolist() == [0, 0, 0]
    assert grey[1, 2].tolist() == display_uint8(np.full((1, 1, 3), 0.5), OutputSettings())[0, 0].tolist()


def test_results_use_their_own_output_settings():
    class Fake:
        def to_uint8(self):
            return _tile((7, 8, 9), (3, 4))

    assert show_module.as_uint8(Fake()).tolist() == _tile((7, 8, 9), (3, 4)).tolist()


def test_rendered_result_shows_as_its_png():
    scene = rasterizer.scene_from_dict({
        "render": {"width": 24, "height": 16, "backend": "numpy"},
        "lights": [{"type": "directional", "direction": [0, 0, -1]}],
        "objects": [{"mesh": "sphere", "subdivisions": 1}],
    })
    result = rasterizer.render(scene)
    from_png = np.asarray(Image.open(io.BytesIO(result._repr_png_())).convert("RGB"))
    assert np.array_equal(from_png, result.to_uint8())
    assert from_png.max() > 0  # not a black picture
    assert np.array_equal(show_module.as_uint8(result), result.to_uint8())


def test_bad_inputs_say_what_is_wrong():
    with pytest.raises(ValueError, match="one title per image"):
        show_module.sheet([_tile((1, 2, 3))], ["a", "b"])
    with pytest.raises(ValueError, match="shape"):
        show_module.as_uint8(np.zeros((2, 3, 5)))
    with pytest.raises(ValueError, match="at least one"):
        show_module.sheet([], [])


def test_outside_jupyter_it_writes_a_png(tmp_path, capsys):
    tiles = [_tile((10, 200, 30)), None]
    written = rasterizer.show(tiles, ["green", "missing"], path=tmp_path / "sheet.png")
    assert written == tmp_path / "sheet.png"
    saved = np.asarray(Image.open(written).convert("RGB"))
    assert np.array_equal(saved, show_module.sheet(tiles, ["green", "missing"]))
    # No path and no display: a temporary PNG, its path printed.
    written = rasterizer.show(tiles[0], "one")
    try:
        assert written.exists() and str(written) in capsys.readouterr().out
        assert np.array_equal(np.asarray(Image.open(written).convert("RGB")), show_module.sheet([tiles[0]], ["one"]))
    finally:
        written.unlink()


def test_in_jupyter_it_displays_inline(monkeypatch, tmp_path):
    pytest.importorskip("IPython")
    import IPython.display

    shown = []
    monkeypatch.setattr(show_module, "_in_jupyter", lambda: True)
    monkeypatch.setattr(IPython.display, "display", lambda obj: shown.append(obj))
    assert rasterizer.show([_tile((1, 2, 3))], ["x"]) is None
    assert len(shown) == 1
    png = np.asarray(Image.open(io.BytesIO(shown[0].data)).convert("RGB"))
    assert np.array_equal(png, show_module.sheet([_tile((1, 2, 3))], ["x"]))
    # With a path it is displayed and written.
    assert rasterizer.show([_tile((1, 2, 3))], ["x"], path=tmp_path / "s.png") == tmp_path / "s.png"
    assert len(shown) == 2
