"""Texture images: the files a scene names, decoded once, and their mipmap pyramids.

A material's `diffuse_map` (scene key, or MTL `map_Kd`) or `opacity_map`
(MTL `map_d`, read by `decode_opacity`: alpha or luminance) is an image file,
PNG or JPEG (anything Pillow opens), read through the same gate as every
file a scene names (`scene.files.checked_input`: inside the scene's tree
unless allowed outside, a regular file, at most MAX_BYTES["texture"]), with
at most MAX_TEXTURE_PIXELS texels. Colour maps store display colours, so
they are decoded from sRGB to linear RGB (`scene.vertex_colors.srgb_to_linear`,
the same curve as vertex colours) before anything is filtered: averaging
encoded values would darken every mip level. Data maps are not colours:
a shininess map is read as grey luminance and a normal map as its stored
RGB, both linear (`decode_map`). A grey bump map (r = g = b everywhere, the
height field older exporters write as `bump`) is turned into the normal map
of that height field (`height_normals`) before it is filtered.

Orientation: texture coordinate (0, 0) is the image's bottom-left corner and
(1, 1) its top-right (OpenGL's and OBJ's convention), so the decoded array's
row 0 is the image's bottom row.

The mipmap pyramid (seed-independent, the classic one: Williams 1983) is a
box filter: level k + 1 averages 2 x 2 texels of level k, down to 1 x 1. A
level of odd size drops its last row or column (the next level is
floor(n / 2) wide), which loses at most one texel row per level; a level
of size 1 in one direction averages along the other only.

Decoded images are cached by resolved path, size and modification time, so
validation (which decodes to report a broken file as a `SceneError`) and
the render's pack decode a file once.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

import numpy as np

from rasterizer.scene.errors import SceneError
from rasterizer.scene.files import InputRefused, checked_input

__all__ = ["WRAPS", "FILTERS", "DECODINGS", "HEIGHT_DECODINGS", "height_normals", "MAX_TEXTURE_PIXELS", "TextureError", "decode_texture", "decode_opacity",
           "decode_map", "is_grey", "checked_texture", "mip_pyramid", "texture_bytes"]

#: How texture coordinates outside [0, 1] read the image (`texture_wrap`).
WRAPS = ("repeat", "clamp")
#: How a texel is read (`texture_filter`): the nearest texel, a bilinear blend of 4 on the
#: finest level, or a trilinear blend of 8 on the two mip levels nearest the footprint.
FILTERS = ("nearest", "bilinear", "trilinear")
#: The largest image a texture may be (texels): 8192 x 8192.
MAX_TEXTURE_PIXELS = 1 << 26

_CACHE: OrderedDict[tuple, np.ndarray] = OrderedDict()
_CACHE_SIZE = 8


class TextureError(SceneError):
    """A texture file that cannot be used; `reason` says why without naming it."""

    def __init__(self, shown: str, reason: str):
        super().__init__(f"{shown}: {reason}")
        self.reason = reason


def checked_texture(path: Path, *, root: Path | None = None, allow_outside: bool = True,
                    shown: str | None = None) -> Path:
    """`path` resolved, once it passes the file gate (`scene.files`) and decodes
    (`decode_texture`); TextureError (a SceneError) otherwise, its `reason`
    saying why ("file not found", "not an image Pillow can read: ...")."""
    shown = str(path) if shown is None else shown
    try:
        resolved = checked_input(path, "texture", root=root, allow_outside=allow_outside, shown=shown)
    except FileNotFoundError:
        raise TextureError(shown, f"file not found (looked for {str(path)!r})") from None
    except InputRefused as exc:
        raise TextureError(shown, exc.reason) from None
    decode_texture(resolved, shown=shown)
    return resolved


def _cached(kind: str, path: Path, shown: str):
    """(key, the decoded image or None): a decode of `kind` is cached by the
    file's path, size and modification time, so an edited image is read again."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise TextureError(shown, f"cannot read: {exc.strerror or exc}") from None
    key = (kind, str(path), st.st_size, st.st_mtime_ns)
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
    return key, hit


def _keep(key, image: np.ndarray) -> np.ndarray:
    """Cache `image` under `key`, dropping the least recently used beyond `_CACHE_SIZE`."""
    _CACHE[key] = image
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return image


def decode_texture(path: Path, *, shown: str | None = None) -> np.ndarray:
    """The image at `path` (already through the file gate) as a read-only
    (H, W, 4) float32 array: linear RGB decoded from sRGB, and alpha (1 where
    the image has none), row 0 the image's bottom row. TextureError when
    Pillow cannot decode it or it is too large."""
    shown = str(path) if shown is None else shown
    key, hit = _cached("colour", path, shown)
    if hit is not None:
        return hit
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            w, h = img.size
            if w * h > MAX_TEXTURE_PIXELS:
                raise TextureError(shown, f"{w} x {h} texels, over the limit of {MAX_TEXTURE_PIXELS} "
                                          "(MAX_TEXTURE_PIXELS); scale the image down")
            rgba = np.asarray(img.convert("RGBA"), dtype=np.uint8)
    except TextureError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
        raise TextureError(shown, f"not an image Pillow can decode ({type(exc).__name__}: {exc})") from None
    from rasterizer.scene.vertex_colors import srgb_to_linear

    out = np.empty(rgba.shape, dtype=np.float32)
    out[..., :3] = srgb_to_linear(rgba[..., :3] / 255.0)
    out[..., 3] = rgba[..., 3] / 255.0
    out = np.ascontiguousarray(out[::-1])  # row 0: the bottom row (v = 0)
    out.flags.writeable = False
    return _keep(key, out)


def decode_opacity(path, *, shown: str | None = None) -> np.ndarray:
    """The opacity map at `path` (already through the file gate, and checked
    by `checked_texture`) as a read-only (H, W) float32 array in [0, 1], row 0
    the image's bottom row: its alpha channel when the image has one (a mode
    with "A", or a palette or grey image with a transparent colour), else its
    luminance (Pillow's "L", ITU-R 601 luma of the stored values: opacity is
    data, so no sRGB decoding). Cached like `decode_texture`."""
    path = Path(path)
    shown = str(path) if shown is None else shown
    key, hit = _cached("opacity", path, shown)
    if hit is not None:
        return hit
    from PIL import Image

    try:
        with Image.open(path) as img:
            if "A" in img.getbands() or "transparency" in img.info:
                values = np.asarray(img.convert("RGBA"), dtype=np.uint8)[..., 3]
            else:
                values = np.asarray(img.convert("L"), dtype=np.uint8)
    except (OSError, ValueError, SyntaxError) as exc:
        raise TextureError(shown, f"not an image Pillow can decode ({type(exc).__name__}: {exc})") from None
    out = np.ascontiguousarray((values / 255.0).astype(np.float32)[::-1])
    out.flags.writeable = False
    return _keep(key, out)


#: How each kind of map's texels are decoded (`decode_map`): a colour map from sRGB
#: (`decode_texture`), a grey map's luminance and a normal map's RGB as stored (data, linear),
#: and a grey bump map's heights as the normal map of the height field, its differences
#: taken across the edges as the map's wrap mode reads it (`height_normals`).
HEIGHT_DECODINGS = {"repeat": "height, repeat", "clamp": "height, clamp"}
DECODINGS = ("colour", "grey", "vector") + tuple(HEIGHT_DECODINGS.values())


def height_normals(heights: np.ndarray, wrap: str) -> np.ndarray:
    """(H, W, 3) unit tangent-space normals of the height field `heights`
    (H, W), row 0 at v's low end and column 0 at u's, in units where a rise
    of 1 (black to white) over one texel is a 45 degree slope: the normal of
    the surface z = h(u, v), (-dh/du, -dh/dv, 1) normalized, with central
    differences (h[c + 1] - h[c - 1]) / 2. Across the image's edges the
    neighbours are those the wrap mode reads: the opposite edge ("repeat"),
    or the edge texel itself ("clamp", a one-sided half difference there).
    The normal map's multiplier (`bump_scale`, MTL `-bm`) scales x and y
    afterwards, which for a height field is the same as scaling the heights."""
    h = np.asarray(heights, dtype=np.float64)
    mode = "wrap" if wrap == "repeat" else "edge"
    padded = np.pad(h, 1, mode=mode)
    du = 0.5 * (padded[1:-1, 2:] - padded[1:-1, :-2])
    dv = 0.5 * (padded[2:, 1:-1] - padded[:-2, 1:-1])
    n = np.stack([-du, -dv, np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def decode_map(path, decoding: str, *, shown: str | None = None) -> np.ndarray:
    """The map at `path` as a read-only (H, W, 4) float32 array, row 0 the
    image's bottom row, decoded as `decoding` says: "colour" (`decode_texture`:
    sRGB to linear), "grey" (Pillow's "L" luminance of the stored values / 255
    in r, g and b: a shininess map is data, not a colour), "vector" (the
    stored RGB / 255: a normal map's components, not sRGB-decoded), or one
    of `HEIGHT_DECODINGS` (the luminance / 255 as heights, stored as the
    vector decoding of their normals, (n + 1) / 2: `height_normals`). Alpha
    is 1 in the data decodings. Cached like `decode_texture`."""
    path = Path(path)
    if decoding == "colour":
        return decode_texture(path, shown=shown)
    shown = str(path) if shown is None else shown
    key, hit = _cached(decoding, path, shown)
    if hit is not None:
        return hit
    from PIL import Image

    try:
        with Image.open(path) as img:
            if decoding == "grey" or decoding in HEIGHT_DECODINGS.values():
                values = np.repeat(np.asarray(img.convert("L"), dtype=np.uint8)[..., None], 3, axis=2)
            else:
                values = np.asarray(img.convert("RGB"), dtype=np.uint8)
    except (OSError, ValueError, SyntaxError) as exc:
        raise TextureError(shown, f"not an image Pillow can decode ({type(exc).__name__}: {exc})") from None
    out = np.ones(values.shape[:2] + (4,), dtype=np.float32)
    out[..., :3] = values / 255.0
    out = out[::-1]
    for wrap, height_decoding in HEIGHT_DECODINGS.items():
        if decoding == height_decoding:
            out[..., :3] = 0.5 * (height_normals(out[..., 0], wrap) + 1.0)
    out = np.ascontiguousarray(out)
    out.flags.writeable = False
    return _keep(key, out)


def is_grey(path, *, shown: str | None = None) -> bool:
    """Whether the image at `path` stores one value per texel (r = g = b
    everywhere): a bump map that is a height field, not a normal map
    (decoded by one of `HEIGHT_DECODINGS`)."""
    rgb = decode_map(path, "vector", shown=shown)[..., :3]
    return bool((rgb[..., 0] == rgb[..., 1]).all() and (rgb[..., 1] == rgb[..., 2]).all())


def mip_pyramid(image: np.ndarray) -> list[np.ndarray]:
    """Levels 0 (the image) .. n of the box-filtered pyramid of (H, W, C)
    `image`, each half the size of the one before (floored, at least 1),
    ending at 1 x 1. Sums are float64, stored as the image's dtype."""
    levels = [image]
    level = image
    while level.shape[0] > 1 or level.shape[1] > 1:
        h, w = level.shape[:2]
        a = level.astype(np.float64)
        if h > 1:
            a = 0.5 * (a[0:h - h % 2:2] + a[1:h - h % 2:2])
        if w > 1:
            a = 0.5 * (a[:, 0:w - w % 2:2] + a[:, 1:w - w % 2:2])
        level = np.ascontiguousarray(a.astype(image.dtype))
        levels.append(level)
    return levels


def texture_bytes(width: int, height: int) -> int:
    """Bytes of one texture's pyramid as the render holds it: float32 RGBA
    texels of every level (at most 4/3 of the finest)."""
    total = 0
    w, h = width, height
    while True:
        total += w * h
        if w == 1 and h == 1:
            break
        w, h = max(1, w // 2), max(1, h // 2)
    return total * 16
