"""Regenerate the golden images: `python -m tests.golden.regenerate [SCENE ...]`.

Only for a reason stated in the commit that updates them (a deliberate
change of the image, never to make a failing test pass). Look at every
image this writes before committing it.
"""

import sys
from pathlib import Path

import rasterizer as rz

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent


def main(names):
    scenes = sorted((ROOT / "scenes").glob("*.toml"))
    for path in scenes:
        if names and path.stem not in names:
            continue
        result = rz.render(rz.load_scene(path))
        out = GOLDEN / f"{path.stem}.png"
        result.save(out)
        print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main(sys.argv[1:])
