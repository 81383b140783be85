"""Show several images side by side with titles: `rasterizer.show(images, titles=...)`.

For notebooks and scripts. The images are laid out by the contact sheet of
`rasterizer sweep` (`image.sheet.contact_sheet`: a grid of tiles, each
title in a strip below its tile), so a notebook's sphere rows look like the
sweep sheets and the seeds' figures (a row of spheres, one label each).

What an image may be:
  - anything with `to_uint8()` (a `Result`): encoded as its own output
    settings say (sRGB, exposure, tone, ...), as a saved PNG would be;
  - a uint8 array, (H, W, 3), (H, W, 4) (alpha dropped) or (H, W): shown as is;
  - a float array, (H, W, 3) or (H, W): linear radiance, encoded with the
    default output settings (clamped, sRGB) as `render` would encode it;
    non-finite values (the depth map's inf where empty) show as black.
  - None: a dark "missing" tile, as a failed sweep job.

Titles are drawn with Pillow's built-in font, which has Latin letters,
digits and punctuation but no Greek ("alpha = 0.3", not the letter).

Where it goes: in a Jupyter kernel the sheet is displayed inline; with
`path=` it is also written there as a PNG; outside Jupyter with no
`path`, it is written to a temporary PNG whose path is printed, so a
script on a machine without a display still gets the picture.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Columns when `columns` is not given: one row up to this many images.
DEFAULT_COLUMNS = 8


def as_uint8(image) -> np.ndarray | None:
    """(H, W, 3) uint8 pixels of one image (see the module docstring)."""
    if image is None:
        return None
    if hasattr(image, "to_uint8"):
        return np.array(image.to_uint8())  # a copy: the encode may hand out a reused frame buffer
    array = np.asarray(image)
    if array.ndim == 2:
        array = np.repeat(array[:, :, None], 3, axis=2)
    if array.ndim != 3 or array.shape[2] not in (3, 4) or array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"an image must be (H, W), (H, W, 3) or (H, W, 4); got shape {array.shape}")
    array = array[:, :, :3]
    if array.dtype == np.uint8:
        return np.ascontiguousarray(array)
    if array.dtype == bool or not np.issubdtype(array.dtype, np.number):
        raise ValueError(f"an image must hold uint8 pixels or float radiance; got dtype {array.dtype}")
    from rasterizer.image.write import display_uint8
    from rasterizer.scene.schema import OutputSettings

    rgb = np.where(np.isfinite(array), array, 0.0).astype(np.float64)
    return np.array(display_uint8(rgb, OutputSettings()))  # a copy: display_uint8 may hand out a reused buffer


def upscale(pixels: np.ndarray, factor: int) -> np.ndarray:
    """Nearest-neighbour enlargement by a whole factor (pixels stay square and sharp)."""
    if factor == 1:
        return pixels
    return np.repeat(np.repeat(pixels, factor, axis=0), factor, axis=1)


def sheet(images, titles=None, columns: int | None = None, scale: int = 1) -> np.ndarray:
    """(H, W, 3) uint8: the images in a grid of `columns` (default: one row of
    up to DEFAULT_COLUMNS), each enlarged `scale` times, its title below it."""
    from rasterizer.image.sheet import contact_sheet

    if hasattr(images, "to_uint8") or isinstance(images, np.ndarray):
        images = [images]
    images = list(images)
    if not images:
        raise ValueError("show() needs at least one image")
    if titles is None:
        titles = [""] * len(images)
    elif isinstance(titles, str):
        titles = [titles]
    titles = [str(t) for t in titles]
    if len(titles) != len(images):
        raise ValueError(f"show() got {len(images)} images and {len(titles)} titles; give one title per image")
    scale = int(scale)
    if scale < 1:
        raise ValueError(f"scale must be a whole number >= 1, got {scale}")
    tiles = [None if (p := as_uint8(image)) is None else upscale(p, scale) for image in images]
    if columns is None:
        columns = min(len(images), DEFAULT_COLUMNS)
    return contact_sheet(tiles, titles, columns)


def _in_jupyter() -> bool:
    """True inside a Jupyter kernel (where `display` renders inline)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def show(images, titles=None, *, columns: int | None = None, scale: int = 1, path=None) -> Path | None:
    """Show `images` side by side with `titles` below them (module docstring).

    `images`: one image or a list (Results, uint8 or float arrays, None);
    `titles`: one string per image; `columns`: images per row; `scale`: a
    whole enlargement factor (nearest neighbour, for small images);
    `path`: also write the sheet there as a PNG.

    Returns the path of the PNG written (`path`, or outside Jupyter a
    temporary file, whose path is also printed), or None when the sheet was
    only displayed inline.
    """
    pixels = sheet(images, titles, columns, scale)
    inline = _in_jupyter()
    if inline:
        from io import BytesIO

        from IPython.display import Image, display
        from PIL import Image as PILImage

        buf = BytesIO()
        PILImage.fromarray(pixels).save(buf, format="PNG")
        display(Image(data=buf.getvalue(), format="png"))
    if path is None and inline:
        return None
    from rasterizer.image.sheet import write_sheet

    if path is None:
        import tempfile

        handle = tempfile.NamedTemporaryFile(prefix="rasterizer-show-", suffix=".png", delete=False)
        handle.close()
        written = write_sheet(handle.name, pixels)
        print(f"rasterizer.show: wrote {written}")
        return written
    return write_sheet(path, pixels)


__all__ = ["as_uint8", "sheet", "show", "upscale"]
