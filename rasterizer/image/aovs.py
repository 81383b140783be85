"""AOV images: depth, normal and face id as viewable PNGs or float arrays.

Written beside the main output: for `OUT.png`, `OUT.depth.png`,
`OUT.normal.png`, `OUT.face.png`; for `OUT.npy` the same names with `.npy`
holding the raw values; for `OUT.pfm`, `.pfm` files. The mappings:

- depth, PNG: 16-bit greyscale. The covered pixels' window depth is mapped
  linearly from [min, max] over the covered pixels to [0, 65535] (rounded to
  nearest), so near is dark and far is light; empty pixels are 65535 (as far
  as the farthest surface). When every covered pixel has the same depth they
  are all 0.
  Float: (H, W) float32 window depth in [0, 1], +inf where empty.
- normal, PNG: the view-space unit normal n mapped (n + 1) / 2 to 8-bit RGB
  (rounded to nearest); empty pixels are 0 (black). View space looks down
  -z, so surfaces facing the camera are bluish (n_z > 0).
  Float: (H, W, 3) float32 view-space normal, zeros where empty.
- face, PNG: each face id gets a colour from a fixed hash of the id
  (splitmix64's finalizer; every channel in [48, 255], so no face is black),
  the same on every run and machine; empty pixels are black.
  Float: `.npy` holds the (H, W) int32 ids themselves, -1 where empty;
  `.pfm` (float only) holds them as float32, exact below 2**24 faces.
- the lighting terms (ambient, diffuse, specular, emission, fog,
  background, and per light "diffuse@0", ...; `shading.terms`): linear RGB,
  which an 8-bit PNG would clip and encode, so they are always float files:
  (H, W, 3) float32 radiance in `OUT.ambient.npy` beside an `OUT.npy`, else
  in `OUT.ambient.pfm` (beside an `OUT.png` or `OUT.pfm`; PFM as the image's
  own `.pfm`, bottom row first). float32, as the image's own float files:
  their sum is the image to float32 rounding.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from rasterizer.shading.aov import AOV_NAMES, split_term

DEPTH_EMPTY_CODE = 65535


def aov_path(base_path, name: str) -> Path:
    """`out.png` + "depth" -> `out.depth.png` (same directory and extension);
    a lighting term is a float file: `out.png` + "diffuse@0" -> `out.diffuse@0.pfm`,
    `out.npy` + "ambient" -> `out.ambient.npy`."""
    base = Path(base_path)
    suffix = base.suffix
    if split_term(name) is not None and suffix.lower() != ".npy":
        suffix = ".pfm"
    return base.with_name(f"{base.stem}.{name}{suffix}")


def depth_to_uint16(depth) -> np.ndarray:
    """(H, W) window depth -> uint16: covered [min, max] -> [0, 65535], empty 65535."""
    d = np.asarray(depth, dtype=np.float64)
    covered = np.isfinite(d)
    out = np.full(d.shape, DEPTH_EMPTY_CODE, dtype=np.uint16)
    if covered.any():
        v = d[covered]
        lo, hi = float(v.min()), float(v.max())
        t = (v - lo) / (hi - lo) if hi > lo else np.zeros_like(v)
        out[covered] = np.clip(np.floor(t * 65535.0 + 0.5), 0, 65535).astype(np.uint16)
    return out


def normal_to_uint8(normal) -> np.ndarray:
    """(H, W, 3) normals in [-1, 1] -> uint8 RGB, (n + 1) / 2; exact zeros (empty) -> 0."""
    n = np.nan_to_num(np.asarray(normal, dtype=np.float64), nan=0.0)
    empty = np.all(n == 0.0, axis=-1)
    q = np.clip(np.floor((np.clip(n, -1.0, 1.0) + 1.0) * 0.5 * 255.0 + 0.5), 0, 255).astype(np.uint8)
    q[empty] = 0
    return q


def _splitmix64(x: np.ndarray) -> np.ndarray:
    z = x.astype(np.uint64) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def face_colors(face) -> np.ndarray:
    """(H, W) face ids -> (H, W, 3) uint8 colours, a fixed hash per id; -1 (empty) -> black."""
    f = np.asarray(face)
    out = np.zeros(f.shape + (3,), dtype=np.uint8)
    covered = f >= 0
    if covered.any():
        ids, inverse = np.unique(f[covered], return_inverse=True)
        with np.errstate(over="ignore"):
            h = _splitmix64(np.asarray(ids, dtype=np.int64).astype(np.uint64))
        palette = np.empty((len(ids), 3), dtype=np.uint8)
        for c in range(3):
            byte = (h >> np.uint64(8 * c)) & np.uint64(0xFF)
            palette[:, c] = (48 + (byte * np.uint64(208)) // np.uint64(256)).astype(np.uint8)
        out[covered] = palette[inverse.reshape(-1)]
    return out


def aov_png(name: str, depth, normal, face) -> np.ndarray:
    """The pixels of AOV `name` as its PNG holds them."""
    if name == "depth":
        return depth_to_uint16(depth)
    if name == "normal":
        return normal_to_uint8(normal)
    if name == "face":
        return face_colors(face)
    raise ValueError(f"unknown AOV {name!r}; expected one of {', '.join(AOV_NAMES)}")


def aov_array(name: str, depth, normal, face, ext: str) -> np.ndarray:
    """The raw values of AOV `name` as its `.npy` (or `.pfm`) file holds them."""
    if name == "depth":
        return np.asarray(depth, dtype=np.float32)
    if name == "normal":
        return np.asarray(normal, dtype=np.float32)
    if name == "face":
        return np.asarray(face, dtype=np.float32 if ext == ".pfm" else np.int32)
    raise ValueError(f"unknown AOV {name!r}; expected one of {', '.join(AOV_NAMES)}")


def aov_writers(
    base_path,
    names,
    depth,
    normal,
    face,
    metadata: Mapping[str, str] | None = None,
    terms: Mapping[str, np.ndarray] | None = None,
) -> list[tuple[Path, object]]:
    """(path, write) per named AOV beside `base_path` (format by its
    extension; the lighting terms, from `terms`, as float files), for
    `image.write.commit_together`.

    `normal` may be None only when "normal" is not among `names`, and
    `terms` must hold every lighting term among them.
    """
    from rasterizer.image.png import encode_png
    from rasterizer.image.pfm import pfm_bytes
    from rasterizer.image.write import OutputError, check_extension

    from rasterizer.shading.aov import aov_names

    base = Path(base_path)
    ext = check_extension(base)
    names = aov_names(names)
    if "normal" in names and normal is None:
        raise ValueError("the normal AOV was not computed; render with aovs=('normal',)")
    terms = terms or {}
    missing = [n for n in names if split_term(n) is not None and n not in terms]
    if missing:
        raise ValueError(f"the AOV {missing[0]!r} was not computed; render with aovs=({missing[0]!r},)")
    writers = []
    for name in names:
        path = aov_path(base, name)
        if name in terms:
            # Linear RGB as float32, the image's own float format (module docstring).
            radiance = np.ascontiguousarray(terms[name], dtype=np.float32)
            if path.suffix.lower() == ".npy":
                writers.append((path, lambda f, arr=radiance: np.save(f, arr, allow_pickle=False)))
            else:
                data = pfm_bytes(radiance)
                writers.append((path, lambda f, data=data: f.write(data)))
        elif ext == ".png":
            text = dict(metadata or {})
            text["rasterizer-aov"] = name
            data = encode_png(aov_png(name, depth, normal, face), text)
            writers.append((path, lambda f, data=data: f.write(data)))
        elif ext == ".pfm":
            data = pfm_bytes(aov_array(name, depth, normal, face, ext))
            writers.append((path, lambda f, data=data: f.write(data)))
        elif ext == ".npy":
            arr = np.ascontiguousarray(aov_array(name, depth, normal, face, ext))
            writers.append((path, lambda f, arr=arr: np.save(f, arr, allow_pickle=False)))
        else:  # pragma: no cover - check_extension refuses the rest
            raise OutputError(f"unsupported AOV format {ext!r}")
    return writers


def write_aovs(base_path, names, depth, normal, face, metadata: Mapping[str, str] | None = None,
               terms: Mapping[str, np.ndarray] | None = None) -> list[Path]:
    """Write each named AOV beside `base_path` (format by its extension); returns the paths.

    All are committed together (`image.write.commit_together`): a failure
    leaves every earlier file as it was."""
    from rasterizer.image.write import commit_together

    return commit_together(aov_writers(base_path, names, depth, normal, face, metadata, terms=terms))


__all__ = [
    "aov_path",
    "depth_to_uint16",
    "normal_to_uint8",
    "face_colors",
    "aov_png",
    "aov_array",
    "aov_writers",
    "write_aovs",
]
