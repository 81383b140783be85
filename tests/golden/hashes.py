"""Hashes of every output of a matrix of renders, to show that a change keeps the bytes.

    PYTHONPATH=CHECKOUT python -m tests.golden.hashes write OUT.json
    python -m tests.golden.hashes compare BEFORE.json AFTER.json

`write` renders every bundled scene (small sizes) through every visibility
path ("auto" too), shading mode and backend, plus the normal AOV, float32
shading, supersampling and `prune=False`, and records the sha256 of the
linear RGB, depth, face and normal arrays, of the 8-bit image, and of
`stats` without its timings (or the error a case raises). Run it on the
checkout before a restructuring and on the one after; `compare` lists the
cases that differ (paths of the two checkouts quoted in warnings aside)
and exits 1 if any does.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
VISIBILITY = ("zbuffer", "scanline", "abuffer", "raycast", "auto")
EXTRA = (
    dict(visibility="auto", shading="phong", backend="numba", shading_precision="float32"),
    dict(visibility="auto", shading="gouraud", backend="numba", shading_precision="float32"),
    dict(visibility="auto", shading="flat", backend="numpy", shading_precision="float32"),
    dict(visibility="zbuffer", shading="phong", backend="numba", samples=2),
    dict(visibility="abuffer", shading="phong", backend="numba", samples=2),
    dict(visibility="raycast", shading="phong", backend="numpy", samples=2),
)


def digest(a) -> str | None:
    if a is None:
        return None
    a = np.ascontiguousarray(a)
    return hashlib.sha256(a.tobytes() + str(a.dtype).encode() + str(a.shape).encode()).hexdigest()[:16]


def cases():
    """(options, aovs, prune) of every render per scene."""
    base = [dict(visibility=v, shading=s, backend=b) for v in VISIBILITY for s in ("flat", "gouraud", "phong")
            for b in ("numba", "numpy")]
    for options in base + list(EXTRA):
        size = dict(width=32, height=24) if "samples" in options else dict(width=48, height=36)
        for aovs in ((), ("normal",)):
            if aovs and (options["backend"] != "numba" or "samples" in options):
                continue
            both = options["backend"] == "numba" and not aovs and options["visibility"] == "auto"
            for prune in (True, False) if both else (True,):
                yield {**options, **size}, aovs, prune


def write(out: Path) -> int:
    import rasterizer as rz

    found = {}
    for path in sorted((ROOT / "scenes").glob("*.toml")):
        scene = rz.load_scene(path)
        for options, aovs, prune in cases():
            key = f"{path.name}|{json.dumps(options, sort_keys=True)}|{aovs}|prune={prune}"
            try:
                r = rz.render(scene, aovs=aovs, prune=prune, **options)
            except Exception as e:  # an error is an output too: it must stay the same
                found[key] = {"error": f"{type(e).__name__}: {e}"}
                continue
            stats = {k: v for k, v in r.stats.items() if k != "time"}
            found[key] = {"rgb": digest(r.rgb), "depth": digest(r.depth), "face": digest(r.face),
                          "normal": digest(r.normal), "u8": digest(r.to_uint8()),
                          "stats": json.dumps(stats, sort_keys=True, default=str).replace(str(ROOT), "ROOT")}
    out.write_text(json.dumps(found, indent=0, sort_keys=True))
    print(f"{len(found)} cases -> {out}")
    return 0


def compare(before: Path, after: Path) -> int:
    a, b = json.loads(before.read_text()), json.loads(after.read_text())
    differ = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    for k in differ[:20]:
        fields = sorted(f for f in set(a.get(k) or {}) | set(b.get(k) or {})
                        if (a.get(k) or {}).get(f) != (b.get(k) or {}).get(f))
        print(f"differs: {k}: {', '.join(fields)}")
    print(f"{len(a)} vs {len(b)} cases, {len(differ)} differ")
    return 1 if differ or len(a) != len(b) else 0


def main(argv) -> int:
    if len(argv) == 2 and argv[0] == "write":
        return write(Path(argv[1]))
    if len(argv) == 3 and argv[0] == "compare":
        return compare(Path(argv[1]), Path(argv[2]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
