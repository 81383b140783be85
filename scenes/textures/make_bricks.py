"""Write the brick maps of scenes/textured_maps.toml: `python scenes/textures/make_bricks.py`.

Three 128 x 128 PNGs beside this script, from one height field of bricks in
a running bond (4 courses of 2 bricks per tile, so the maps tile with
`texture_wrap = "repeat"`), deterministic (a fixed seed):

  bricks_diffuse.png   sRGB colour: red-brown bricks, each a little
                       different, with speckle; light grey mortar;
  bricks_specular.png  sRGB grey: the bricks' faces somewhat glossy
                       (glazed), their bevels and the mortar matte;
  bricks_normal.png    the tangent-space normal of the height field
                       (x along +u, image columns; y along +v, up the
                       image), encoded as (n + 1) / 2 in 8 bits (not sRGB).

The height is 1 on a brick's face and 0 in the mortar, with a bevel of
BEVEL texels (a smooth ramp) at each brick's edge, plus a little noise on
the faces; the normal is normalize(-S dh/dx, -S dh/dy, 1) by central
differences with wrap-around, S = STRENGTH.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

SIZE = 128
COURSES = 4  # brick rows per tile
BRICKS = 2  # bricks per course
MORTAR = 3.0  # texels of mortar between bricks
BEVEL = 3.0  # texels over which a brick's edge rounds off
STRENGTH = 3.0  # height units per texel in the normal's slope
HERE = Path(__file__).resolve().parent


def height_and_ids() -> tuple[np.ndarray, np.ndarray]:
    """(height in [0, 1], brick id or -1 in the mortar), row 0 the image's top row."""
    rows, cols = np.mgrid[0:SIZE, 0:SIZE].astype(np.float64) + 0.5
    course_h = SIZE / COURSES
    brick_w = SIZE / BRICKS
    course = np.floor(rows / course_h)
    # Running bond: every other course shifted by half a brick.
    x = (cols + (course % 2) * brick_w / 2.0) % SIZE
    brick = np.floor(x / brick_w)
    # Distance to the nearest joint (in texels), minus half the mortar.
    dy = np.minimum(rows - course * course_h, (course + 1) * course_h - rows)
    dx = np.minimum(x - brick * brick_w, (brick + 1) * brick_w - x)
    d = np.minimum(dx, dy) - MORTAR / 2.0
    ramp = np.clip(d / BEVEL, 0.0, 1.0)
    height = ramp * ramp * (3.0 - 2.0 * ramp)  # smoothstep bevel
    rng = np.random.default_rng(18)
    height = height + 0.04 * rng.random((SIZE, SIZE)) * (d > 0)
    ids = np.where(d > 0, course * BRICKS + brick, -1).astype(int)
    return height, ids


def normal_map(height: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 tangent-space normals of `height` (row 0 the top)."""
    dh_dx = 0.5 * (np.roll(height, -1, axis=1) - np.roll(height, 1, axis=1))
    # +v runs up the image: the row below is the lower v.
    dh_dv = 0.5 * (np.roll(height, 1, axis=0) - np.roll(height, -1, axis=0))
    n = np.stack([-STRENGTH * dh_dx, -STRENGTH * dh_dv, np.ones_like(height)], axis=2)
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    return np.clip(np.floor((n + 1.0) * 0.5 * 255.0 + 0.5), 0, 255).astype(np.uint8)


def colour_maps(height: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    tint = rng.uniform(0.8, 1.15, size=(COURSES * BRICKS, 3)) * np.array([1.0, 0.97, 0.95])
    speckle = rng.uniform(0.85, 1.1, size=(SIZE, SIZE, 1))
    brick = np.array([150.0, 62.0, 45.0])
    mortar = np.array([185.0, 180.0, 170.0])
    inside = (ids >= 0)[..., None]
    colour = np.where(inside, brick * tint[np.maximum(ids, 0)] * speckle, mortar * speckle)
    face = np.clip((height - 0.9) / 0.1, 0.0, 1.0)  # the flat face, not the bevel
    gloss = np.where(ids >= 0, 40.0 + 170.0 * face * rng.uniform(0.7, 1.0, size=(SIZE, SIZE)), 15.0)
    return (np.clip(colour, 0, 255).astype(np.uint8),
            np.repeat(np.clip(gloss, 0, 255).astype(np.uint8)[..., None], 3, axis=2))


def main() -> None:
    height, ids = height_and_ids()
    diffuse, specular = colour_maps(height, ids)
    Image.fromarray(diffuse).save(HERE / "bricks_diffuse.png")
    Image.fromarray(specular).save(HERE / "bricks_specular.png")
    Image.fromarray(normal_map(height)).save(HERE / "bricks_normal.png")
    for name in ("bricks_diffuse.png", "bricks_specular.png", "bricks_normal.png"):
        print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
