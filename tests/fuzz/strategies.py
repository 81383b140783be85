"""Hypothesis strategies for hostile input: scenes, OBJ and MTL files, mesh arrays.

Each draws mostly well-formed input with values from the edges of what is
allowed (zero, huge, tiny, negative, NaN, infinity, wrong types, strings
where numbers go), so that one example exercises validation and, when it
passes, the render behind it.
"""

from __future__ import annotations

import copy
import math

import numpy as np
from hypothesis import strategies as st

EDGE_FLOATS = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e-300, 1e-15, 1e15, 2e15, 1e300, -1e300,
                               math.inf, -math.inf, math.nan, 5e-324, 1.7976931348623157e308])
NUMBER = st.one_of(st.floats(-10, 10), st.floats(allow_nan=True, allow_infinity=True), EDGE_FLOATS,
                   st.integers(-5, 5), st.integers(-(10 ** 30), 10 ** 30))
JUNK = st.one_of(st.none(), st.booleans(), st.text(max_size=8), st.lists(st.integers(), max_size=4),
                 st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))
SANE_NUMBER = st.one_of(st.floats(0.01, 5), st.integers(1, 8))
#: Mostly a value most keys accept, sometimes an edge value or junk: a case
#: then usually fails on one key, and often passes validation and renders.
MAYBE_NUMBER = st.one_of(SANE_NUMBER, SANE_NUMBER, SANE_NUMBER, SANE_NUMBER, SANE_NUMBER, NUMBER, JUNK)


def vec3(elem=None):
    elem = elem if elem is not None else st.one_of(NUMBER, JUNK)
    sane = st.lists(st.floats(-6, 6), min_size=3, max_size=3)
    odd = st.one_of(st.lists(elem, min_size=3, max_size=3), st.lists(elem, max_size=5), JUNK)
    return st.one_of(sane, sane, sane, sane, sane, odd)


def maybe(key: str, value, p_missing: float = 0.5):
    """A {key: value} entry or nothing."""
    return st.one_of(st.just({}), value.map(lambda x: {key: x}))


def _merge(parts) -> dict:
    out: dict = {}
    for p in parts:
        out.update(p)
    return out


def table(**entries):
    return st.tuples(*[maybe(k, v) for k, v in entries.items()]).map(_merge)


def _sane_scene():
    """A valid scene dict: every value in range, small images."""
    f = st.floats(0.05, 4)
    v3 = st.lists(st.floats(-6, 6), min_size=3, max_size=3)
    colour = st.lists(st.floats(0, 1), min_size=3, max_size=3)
    render = table(
        visibility=st.sampled_from(["auto", "zbuffer", "scanline", "abuffer", "raycast"]),
        shading=st.sampled_from(["flat", "gouraud", "phong"]), samples=st.integers(1, 2),
        backend=st.sampled_from(["numba", "numba", "numba", "numpy"]), layers=st.integers(1, 4),
        coverage=st.sampled_from([1, 2, 4]), background=colour, two_sided=st.booleans(),
        shading_precision=st.sampled_from(["float64", "float32"]),
    ).flatmap(lambda t: st.tuples(st.integers(1, 12), st.integers(1, 12)).map(
        lambda wh: {"width": wh[0], "height": wh[1], **t}))
    camera = table(projection=st.sampled_from(["perspective", "orthographic"]), look_at=v3,
                   fov=st.floats(10, 120), height=f).map(lambda t: {"position": [0.3, 0.4, 6.0], **t})
    lit = dict(color=colour, intensity=f)
    light = st.one_of(
        table(**lit, attenuation=st.just([1, 0.1, 0.01])).map(
            lambda t: {"type": "point", "position": [2.0, 3.0, 4.0], **t}),
        table(**lit).map(lambda t: {"type": "directional", "direction": [0.1, -1.0, -0.2], **t}),
        table(**lit, cutoff=st.floats(5, 90), exponent=st.floats(0, 20)).map(
            lambda t: {"type": "spot", "position": [0.0, 4.0, 2.0], "direction": [0.0, -1.0, -0.4], **t}),
    )
    terms = dict(ka=st.floats(0, 1), kd=st.floats(0, 1), ks=st.floats(0, 1), opacity=st.floats(0.05, 1),
                 emission=colour)
    material = st.one_of(
        table(model=st.sampled_from(["phong", "blinn-phong", "lambert", "phong-normalized",
                                     "blinn-phong-normalized", "unlit"]), shininess=st.floats(1, 200), **terms),
        table(roughness=st.floats(0.05, 1), **terms).map(lambda t: {"model": "cook-torrance", **t}),
    ).flatmap(lambda t: colour.map(lambda c: {"color": c, **t}))
    transform = table(translate=st.lists(st.floats(-1, 1), min_size=3, max_size=3), rotate=v3,
                      scale=st.floats(0.3, 2))
    primitive = st.fixed_dictionaries(
        {"mesh": st.sampled_from(["sphere", "cube", "plane", "teapot", "uv-sphere"])},
        optional={"subdivisions": st.integers(0, 3), "size": f, "material": st.sampled_from(["m0", "m1"]),
                  "transform": transform, "cull": st.booleans(), "level": st.integers(1, 3)})
    # Primitive parameters only where they belong, so the draw stays valid.
    primitive = primitive.map(lambda o: {k: v for k, v in o.items()
                                         if (k != "subdivisions" or o["mesh"] == "sphere")
                                         and (k != "size" or o["mesh"] in ("cube", "plane"))
                                         and (k != "level" or o["mesh"] == "teapot")})
    # The teapot at its default level is 4,000 triangles: keep it coarse (the ray cast loops over them).
    primitive = primitive.map(lambda o: {"level": 2, **o} if o["mesh"] == "teapot" else o)
    quad = st.fixed_dictionaries({"mesh": st.builds(lambda: {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0],
                                                                           [-1, 1, 0]], "faces": [[0, 1, 2, 3]]})},
                                 optional={"material": st.sampled_from(["m0", "m1"]), "transform": transform})
    return st.fixed_dictionaries({
        "render": render, "camera": camera, "lights": st.lists(light, max_size=3),
        "objects": st.lists(st.one_of(primitive, primitive, quad), min_size=1, max_size=3),
        "materials": st.fixed_dictionaries({"m0": material, "m1": material}),
    })


def _leaves(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _leaves(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _leaves(v, prefix + (i,))


@st.composite
def _corrupted(draw, scene):
    """`scene` with one key or element replaced by a hostile value, or one unknown key added."""
    scene = copy.deepcopy(scene)  # drawn values may be shared between examples
    paths = list(_leaves(scene))
    path = draw(st.sampled_from(paths))
    node = scene
    for part in path[:-1]:
        node = node[part]
    if draw(st.integers(0, 9)) == 0 and isinstance(node, dict):
        node[draw(st.sampled_from(["colour", "widht", "x" * 200, "", "mesh.file", "\x00"]))] = 1
    else:
        node[path[-1]] = draw(st.one_of(NUMBER, JUNK, EDGE_FLOATS, vec3(), st.text(max_size=4)))
    return scene


valid_scene_dicts = _sane_scene()
#: Half valid scenes (they render), half with one hostile value (a clean error, or a render).
scene_dicts = st.one_of(valid_scene_dicts, valid_scene_dicts.flatmap(_corrupted))


# -- OBJ and MTL files -------------------------------------------------------

def _num_text():
    return st.one_of(st.floats(-5, 5).map(repr), st.sampled_from(["nan", "inf", "-inf", "1e309", "1e15", "x", "",
                                                                   "0x10", "1,5", "1e-320"]))


def _index_text(n: int):
    i = st.one_of(st.integers(1, max(n, 1)), st.integers(-max(n, 1), -1), st.sampled_from([0, n + 1, 10 ** 12]))
    return st.one_of(i.map(str), st.tuples(i, i).map(lambda t: f"{t[0]}/{t[1]}"),
                     st.tuples(i, i).map(lambda t: f"{t[0]}//{t[1]}"),
                     st.tuples(i, i, i).map(lambda t: f"{t[0]}/{t[1]}/{t[2]}"), st.just("a/b"))


def obj_lines(n_vertices: int):
    num = _num_text()
    vertex = st.lists(num, min_size=2, max_size=7).map(lambda xs: "v " + " ".join(xs))
    sane_vertex = st.lists(st.floats(-2, 2), min_size=3, max_size=3).map(lambda xs: "v " + " ".join(map(repr, xs)))
    face = st.lists(_index_text(n_vertices), min_size=1, max_size=7).map(lambda xs: "f " + " ".join(xs))
    other = st.one_of(
        st.lists(num, min_size=3, max_size=3).map(lambda xs: "vn " + " ".join(xs)),
        st.lists(num, min_size=2, max_size=3).map(lambda xs: "vt " + " ".join(xs)),
        st.sampled_from(["g body", "o thing", "s 1", "s off", "usemtl red", "usemtl nothing", "mtllib m.mtl",
                         "mtllib missing.mtl", "mtllib ../outside.mtl", "mtllib /dev/zero", "l 1 2", "p 1",
                         "curv 0 1 1 2", "# comment", "", "   ", "\t", "bogus 1 2 3", "f", "v", "usemtl",
                         "\ufeffv 0 0 0", "f 1 2 3 \\"]),
    )
    body = st.lists(st.one_of(sane_vertex, sane_vertex, vertex, face, face, other), max_size=25)
    # Half the files start with one drawable triangle: read leniently (the
    # default), the hostile lines after it are skipped and it still renders.
    return st.tuples(st.booleans(), body).map(lambda t: (DRAWABLE if t[0] else []) + t[1])


#: A triangle in front of the fuzz scene's camera.
DRAWABLE = ["v -0.5 -0.5 0", "v 0.5 -0.5 0", "v 0 0.5 0", "f 1 2 3"]


mtl_lines = st.lists(st.one_of(
    st.sampled_from(["newmtl red", "newmtl", "newmtl red", "illum 2", "illum 9", "illum x", "map_Kd tex.png",
                     "map_Kd ../../etc/passwd", "d 0.5", "Tr 0.2", "Ns 30", "Ns -1", "Ns 1e309", "Ka 0.1 0.1 0.1",
                     "Kd 0.8 0.2 0.2", "Kd 1", "Kd a b c", "Ks 1 1 1", "Ke 0 0 0", "Ni 1.5", "# c", "", "bogus"]),
    st.lists(_num_text(), min_size=1, max_size=4).map(lambda xs: "Kd " + " ".join(xs)),
), max_size=12)

newlines = st.sampled_from(["\n", "\r\n", "\r"])
encodings = st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "latin-1"])


# -- mesh arrays -------------------------------------------------------------

def mesh_arrays():
    """(positions, faces) NumPy arrays as a Python user builds them, with odd
    dtypes, shapes and values."""
    pos_dtype = st.sampled_from([np.float64, np.float64, np.float32, np.int32, np.float16])
    face_dtype = st.sampled_from([np.int64, np.int64, np.int32, np.uint8, np.float64])

    @st.composite
    def build(draw):
        n = draw(st.integers(0, 40))
        scale = draw(st.sampled_from([1.0, 1e-12, 1e12, 1e20]))
        pos = draw(st.lists(st.tuples(*[st.floats(-2, 2)] * 3), min_size=n, max_size=n))
        positions = (np.array(pos, dtype=np.float64).reshape(n, 3) * scale)
        if draw(st.integers(0, 4)) == 0 and n:
            positions[draw(st.integers(0, n - 1)), draw(st.integers(0, 2))] = draw(EDGE_FLOATS)
        k = draw(st.sampled_from([3, 3, 4, 2, 5]))
        f = draw(st.integers(0, 30))
        index = st.one_of(*[st.integers(0, max(n - 1, 0))] * 12, st.integers(-1, n))
        faces = np.array(draw(st.lists(st.lists(index, min_size=k, max_size=k), min_size=f,
                                       max_size=f)), dtype=np.int64).reshape(f, k)
        with np.errstate(all="ignore"):
            positions = positions.astype(draw(pos_dtype))
            faces = faces.astype(draw(face_dtype))
        if draw(st.integers(0, 9)) == 0:
            positions = positions.T  # the wrong orientation, as users get it
        return positions, faces

    return build()
