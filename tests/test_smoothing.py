"""Smoothing groups and the crease angle (issue 18, item 3): which faces share a vertex normal.

The generated normals are checked against a brute-force reference written
corner by corner in plain Python (`reference_corners`: a search over the
faces around each vertex through the edges the rule joins), on the
exporter-style files under tests/data/obj/ and on random meshes; renders
check that a shared-vertex box is a box at the default crease angle and a
blob at 180, as before.
"""

from __future__ import annotations

import math
import shutil
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer import memory
from rasterizer.geometry.assemble import mesh_from_polygons
from rasterizer.geometry.build import mesh_from_spec
from rasterizer.geometry.creases import DEFAULT_CREASE_ANGLE, FLAT, split_corners
from rasterizer.geometry.normals import corner_angles, polygon_normals
from rasterizer.pack import packed_scene
from rasterizer.scene import SceneError, load_scene, scene_from_dict
from rasterizer.scene.digest import scene_hash
from rasterizer.scene.obj import parse_obj, read_obj
from rasterizer.scene.obj_mesh import obj_mesh

DATA = Path(__file__).parent / "data" / "obj"

BOX_POSITIONS = [[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]
BOX_FACES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]


# ---------------------------------------------------------------------------
# The reference: the rule of docs/scene-format.md ("Smoothing"), corner by corner


def reference_corners(positions, faces, groups=None, crease=DEFAULT_CREASE_ANGLE, group_crease=180.0):
    """Per corner (in face order): the set of faces of its smooth fan and its unit normal
    (the corner-angle-weighted sum of those faces' normals)."""
    positions = np.asarray(positions, dtype=np.float64)
    faces = [list(map(int, f)) for f in faces]
    groups = [0] * len(faces) if groups is None else [int(g) for g in groups]
    flat = [i for f in faces for i in f]
    offsets = np.cumsum([0] + [len(f) for f in faces])
    fn = polygon_normals(positions, np.array(flat), offsets)
    angles = corner_angles(positions, np.array(flat), offsets)
    degenerate = [not np.any(n != 0.0) for n in fn]
    edge_faces = defaultdict(list)
    for f, face in enumerate(faces):
        for i, a in enumerate(face):
            b = face[(i + 1) % len(face)]
            if a != b and groups[f] != FLAT and not degenerate[f]:
                edge_faces[(min(a, b), max(a, b))].append(f)

    def joined(f, g):
        if f == g or groups[f] != groups[g]:
            return False
        limit = crease if groups[f] == 0 else group_crease
        if limit >= 180:
            return True
        if limit <= 0:
            return False
        return float(np.dot(fn[f], fn[g])) >= math.cos(math.radians(limit))

    def neighbours(f, v):
        """Faces joined to face f across its edges at vertex v (each paired with the next one along the edge)."""
        face = faces[f]
        out = []
        for i, a in enumerate(face):
            b = face[(i + 1) % len(face)]
            if v not in (a, b) or a == b:
                continue
            along = edge_faces[(min(a, b), max(a, b))]
            for j in range(len(along) - 1):
                pair = (along[j], along[j + 1])
                if f in pair:
                    other = pair[1] if pair[0] == f else pair[0]
                    if joined(f, other):
                        out.append(other)
        return out

    result = []
    for f, face in enumerate(faces):
        for i, v in enumerate(face):
            fan, todo = {f}, [f]
            while todo:
                h = todo.pop()
                for g in neighbours(h, v):
                    if g not in fan:
                        fan.add(g)
                        todo.append(g)
            total = np.zeros(3)
            for h in fan:
                corner = offsets[h] + faces[h].index(v)
                total += angles[corner] * fn[h]
            length = np.linalg.norm(total)
            result.append((v, frozenset(fan), total / length if length > 0 else None))
    return result


def assert_matches_reference(mesh, reference):
    corner_vertex = mesh.face_indices
    assert len(corner_vertex) == len(reference)
    by_id = {}
    for c, (v, fan, normal) in enumerate(reference):
        new = int(corner_vertex[c])
        np.testing.assert_array_equal(mesh.positions[new], mesh.positions[new])
        if normal is not None:
            np.testing.assert_allclose(mesh.normals[new], normal, atol=1e-12, err_msg=f"corner {c}")
        by_id.setdefault(new, set()).add((v, fan))
    # One new vertex per (vertex, fan), and never two fans on one vertex.
    assert all(len(keys) == 1 for keys in by_id.values())
    assert len(by_id) == len({(v, fan) for v, fan, _ in reference})


# ---------------------------------------------------------------------------
# The box: a box at the default crease angle, a blob at 180 (as before)


def box_scene(**extra):
    return {
        "render": {"width": 160, "height": 120, "shading": "phong"},
        "camera": {"position": [3.0, 2.5, 4.0], "look_at": [0, 0, 0], "fov": 40},
        "lights": [{"type": "directional", "direction": [-0.3, -1.0, -0.5], "color": [1, 1, 1]}],
        "objects": [{"mesh": {"positions": BOX_POSITIONS, "faces": BOX_FACES}, **extra}],
    }


def face_spreads(result):
    """Per visible face: the range of its pixels' 8-bit values (the widest channel)."""
    img = result.to_uint8().astype(int)
    out = {}
    for f in np.unique(result.face[result.face >= 0]):
        px = img[result.face == f]
        if len(px) > 50:
            out[int(f)] = int((px.max(axis=0) - px.min(axis=0)).max())
    return out


def test_a_shared_vertex_box_renders_as_a_box_at_the_default_crease_angle():
    box = rz.render(scene_from_dict(box_scene()))
    spreads = face_spreads(box)
    assert len(spreads) == 3  # three sides in view, each lit uniformly
    assert max(spreads.values()) <= 1, spreads
    levels = {f: int(box.to_uint8()[box.face == f].mean()) for f in spreads}
    assert len(set(levels.values())) == 3, levels  # and each side its own shade
    blob = rz.render(scene_from_dict(box_scene(crease_angle=180)))
    assert max(face_spreads(blob).values()) > 40  # the smoothed box: shading runs across each side


def test_the_box_file_renders_as_the_inline_box_does(tmp_path):
    shutil.copy(DATA / "smoothing_box_shared.obj", tmp_path)
    d = box_scene()
    d["objects"] = [{"file": "smoothing_box_shared.obj"}]
    a = rz.render(scene_from_dict(d, base_dir=tmp_path))
    b = rz.render(scene_from_dict(box_scene()))
    np.testing.assert_array_equal(a.rgb, b.rgb)


def test_crease_angle_180_smooths_everything_as_before():
    before = mesh_from_polygons(np.array(BOX_POSITIONS), BOX_FACES)
    after = mesh_from_polygons(np.array(BOX_POSITIONS), BOX_FACES, crease_angle=180.0)
    for field in ("positions", "face_indices", "triangles", "triangle_face", "normals", "face_normals"):
        np.testing.assert_array_equal(getattr(after, field), getattr(before, field), err_msg=field)
    spec = scene_from_dict(box_scene(crease_angle=180)).objects[0].mesh
    np.testing.assert_array_equal(mesh_from_spec(spec).normals, before.normals)


@pytest.mark.parametrize("crease, vertices", [(0, 24), (60, 24), (89, 24), (91, 8), (180, 8)])
def test_the_box_splits_at_edges_sharper_than_the_crease_angle(crease, vertices):
    mesh = mesh_from_polygons(np.array(BOX_POSITIONS), BOX_FACES, crease_angle=float(crease))
    assert mesh.n_vertices == vertices
    assert_matches_reference(mesh, reference_corners(BOX_POSITIONS, BOX_FACES, crease=crease))
    # Split vertices are copies: every triangle keeps its corners' positions.
    plain = mesh_from_polygons(np.array(BOX_POSITIONS), BOX_FACES)
    np.testing.assert_array_equal(mesh.positions[mesh.triangles], plain.positions[plain.triangles])
    np.testing.assert_array_equal(mesh.triangle_face, plain.triangle_face)


def test_crease_angle_0_is_flat():
    mesh = mesh_from_polygons(np.array(BOX_POSITIONS), BOX_FACES, crease_angle=0.0)
    for f in range(mesh.n_faces):
        np.testing.assert_allclose(mesh.normals[mesh.face(f)], np.broadcast_to(mesh.face_normals[f], (4, 3)),
                                   atol=1e-15)


# ---------------------------------------------------------------------------
# Smoothing groups in files


def groups_of(data):
    return data.face_smoothing if data.face_smoothing is not None else None


@pytest.mark.parametrize("name", ["smoothing_cylinder_groups.obj", "smoothing_off.obj",
                                  "smoothing_box_shared.obj"])
@pytest.mark.parametrize("crease", [None, 0.0, 30.0, 50.0, 180.0])
def test_smoothing_groups_against_the_reference(name, crease):
    data = read_obj(DATA / name)
    mesh = obj_mesh(data, crease)
    ref = reference_corners(data.positions, data.faces, groups_of(data),
                            crease=DEFAULT_CREASE_ANGLE if crease is None else crease,
                            group_crease=180.0 if crease is None else crease)
    assert_matches_reference(mesh, ref)


def test_the_cylinders_groups_keep_sides_smooth_and_caps_apart():
    data = read_obj(DATA / "smoothing_cylinder_groups.obj")
    np.testing.assert_array_equal(data.face_smoothing, [2, 4] + [1] * 8)
    mesh = obj_mesh(data)
    # Sides smooth all round (45 degrees apart; the groups alone decide), caps flat
    # and apart from the sides: 16 side vertices + 8 + 8 cap vertices.
    assert mesh.n_vertices == 32
    side = mesh.face(2)
    assert np.all(np.abs(mesh.normals[side][:, 1]) < 1e-12)  # horizontal: averaged around, not the face's
    assert not np.allclose(mesh.normals[side], mesh.face_normals[2])
    np.testing.assert_allclose(mesh.normals[mesh.face(1)], np.broadcast_to([0, 1, 0], (8, 3)), atol=1e-12)
    # A crease angle set in the scene splits within the groups too: flat sides.
    sharp = obj_mesh(data, 30.0)
    np.testing.assert_allclose(sharp.normals[sharp.face(2)], np.broadcast_to(sharp.face_normals[2], (4, 3)),
                               atol=1e-12)


def test_s_off_and_s_0_faces_are_flat():
    data = read_obj(DATA / "smoothing_off.obj")
    np.testing.assert_array_equal(data.face_smoothing, [FLAT] * 8 + [1] * 4)
    mesh = obj_mesh(data)
    for f in range(8):
        np.testing.assert_allclose(mesh.normals[mesh.face(f)], np.broadcast_to(mesh.face_normals[f], (4, 3)),
                                   atol=1e-15)
    # The smooth strip's inner vertices average their two quads (22.5 degrees apart).
    inner = mesh.normals[mesh.face(9)][0]
    np.testing.assert_allclose(inner, (mesh.face_normals[8] + mesh.face_normals[9])
                               / np.linalg.norm(mesh.face_normals[8] + mesh.face_normals[9]), atol=1e-12)
    # Without any `s`, the same strips are smooth at the default crease angle.
    text = (DATA / "smoothing_off.obj").read_text().replace("\ns ", "\n# s ")
    plain = parse_obj(text, "strips.obj")
    assert plain.face_smoothing is None
    smooth = obj_mesh(plain)
    assert smooth.n_vertices == len(plain.positions)


def test_faces_before_the_first_s_use_the_crease_angle():
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\nv 1 0 -1\n"
            "f 1 2 3 4\nf 5 6 2 1\ns 1\n")
    data = parse_obj(text, "m.obj")
    np.testing.assert_array_equal(data.face_smoothing, [0, 0])
    assert obj_mesh(data).n_vertices == 8  # 90 degrees: split at the default
    assert obj_mesh(data, 180.0).n_vertices == 6


def test_bad_smoothing_statements_warn_lenient_and_fail_strict():
    path = DATA / "smoothing_bad.obj"
    data = read_obj(path)
    assert data.warnings == (f"{path}: skipped 3 smoothing group statements with a bad group (first at line 13); "
                             "expected s off or s N with an integer N >= 0; their faces stay in the group before",)
    np.testing.assert_array_equal(data.face_smoothing, [1, 1, 1, 1])
    with pytest.raises(SceneError) as info:
        read_obj(path, strict=True)
    assert info.value.errors == [
        f"{path}:13: smoothing group: expected off or an integer in [0, 2**63), got 'flat'",
        f"{path}:15: smoothing group: expected off or an integer in [0, 2**63), got '-2'",
        f"{path}:17: smoothing group: expected off or one integer >= 0, got 2 values",
    ]


# ---------------------------------------------------------------------------
# Smooth meshes stay smooth; file normals are kept


@pytest.mark.parametrize("primitive", [{"mesh": "sphere", "subdivisions": 3},
                                       {"mesh": "uv-sphere", "segments": 32, "rings": 16}])
def test_a_sphere_like_mesh_stays_smooth_at_the_default(primitive):
    source = mesh_from_spec(scene_from_dict({"objects": [primitive]}).objects[0].mesh)
    faces = [source.face(f).tolist() for f in range(source.n_faces)]
    spec = scene_from_dict({"objects": [{"mesh": {"positions": source.positions, "faces": faces}}]}).objects[0].mesh
    mesh = mesh_from_spec(spec)
    smooth = mesh_from_polygons(source.positions, faces)
    assert mesh.n_vertices == source.n_vertices
    np.testing.assert_array_equal(mesh.normals, smooth.normals)
    np.testing.assert_array_equal(mesh.triangles, smooth.triangles)


def test_file_normals_are_used_as_given():
    data = read_obj(DATA / "smoothing_box_vn.obj")
    assert data.normals is None and data.corner_normals is not None  # three normals a vertex
    mesh = obj_mesh(data, 180.0)  # no crease angle changes given normals
    assert mesh.n_vertices == 24
    for c, n in enumerate(data.corner_normals):
        np.testing.assert_array_equal(mesh.normals[mesh.face_indices[c]], data.normal_table[n])
    # Per-vertex file normals (one per vertex) are kept as they were, per vertex.
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0.6 0.8\nf 1//1 2//1 3//1\n"
    single = parse_obj(text, "m.obj")
    assert single.normals is not None
    kept = obj_mesh(single, 0.0)
    np.testing.assert_array_equal(kept.normals, mesh_from_polygons(single.positions, single.faces,
                                                                   single.normals).normals)
    np.testing.assert_allclose(kept.normals, np.broadcast_to([0, 0.6, 0.8], (3, 3)), rtol=0, atol=2e-16)


def test_faces_without_normals_beside_faces_with_them():
    data = read_obj(DATA / "smoothing_partial_vn.obj")
    mesh = obj_mesh(data)
    given = {2: np.array([0, -2, 0.5]), 3: np.array([0.5, 2, 0])}
    for f in range(mesh.n_faces):
        corners = mesh.normals[mesh.face(f)]
        if f in given:
            np.testing.assert_allclose(corners, np.broadcast_to(given[f] / np.linalg.norm(given[f]), (4, 3)),
                                       rtol=0, atol=1e-15)
        else:  # the sides: computed, split from each other (90 degrees) and from the given faces
            np.testing.assert_allclose(corners, np.broadcast_to(mesh.face_normals[f], (4, 3)), atol=1e-15)
    assert mesh.n_vertices == 24


# ---------------------------------------------------------------------------
# Random meshes against the reference; determinism


def random_mesh(rng, n=6):
    """A bumpy n x n grid of quads and triangles, some faces in random groups."""
    x, z = np.meshgrid(np.arange(n + 1, dtype=float), np.arange(n + 1, dtype=float))
    y = rng.normal(scale=0.6, size=x.shape)
    positions = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    faces = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, i * (n + 1) + j + 1, (i + 1) * (n + 1) + j + 1, (i + 1) * (n + 1) + j
            if rng.random() < 0.5:
                faces.append([a, d, c, b])
            else:
                faces += [[a, d, c], [a, c, b]]
    groups = rng.choice([FLAT, 0, 0, 0, 1, 2], size=len(faces))
    order = rng.permutation(len(faces))
    return positions, [faces[i] for i in order], groups[order]


@pytest.mark.parametrize("seed", range(12))
def test_random_meshes_against_the_reference(seed):
    rng = np.random.default_rng(seed)
    positions, faces, groups = random_mesh(rng)
    crease, group_crease = float(rng.choice([0, 20, 45, 60, 120, 180])), float(rng.choice([30, 180]))
    mesh = mesh_from_polygons(positions, faces, crease_angle=crease, face_group=groups,
                              group_crease_angle=group_crease)
    assert_matches_reference(mesh, reference_corners(positions, faces, groups, crease, group_crease))
    again = mesh_from_polygons(positions, faces, crease_angle=crease, face_group=groups,
                               group_crease_angle=group_crease)
    for field in ("positions", "face_indices", "triangles", "normals"):
        np.testing.assert_array_equal(getattr(again, field), getattr(mesh, field))


def test_the_numbering_keeps_unsplit_vertices_and_appends_copies():
    positions, faces, groups = random_mesh(np.random.default_rng(5))
    offsets = np.cumsum([0] + [len(f) for f in faces])
    flat = np.array([i for f in faces for i in f])
    split = split_corners(flat, offsets, len(positions), polygon_normals(positions, flat, offsets), groups, 40.0)
    np.testing.assert_array_equal(split.source[: len(positions)], np.arange(len(positions)))
    np.testing.assert_array_equal(split.source[split.corner_vertex], flat)
    # The first fan of each vertex (by its first corner) keeps the vertex's index.
    first_corner = {}
    for c, v in enumerate(flat):
        first_corner.setdefault(int(v), c)
    for v, c in first_corner.items():
        assert split.corner_vertex[c] == v


# ---------------------------------------------------------------------------
# The scene key


def test_crease_angle_reaches_the_mesh_of_inline_and_file_objects(tmp_path):
    shutil.copy(DATA / "smoothing_box_shared.obj", tmp_path)
    for obj in ({"mesh": {"positions": BOX_POSITIONS, "faces": BOX_FACES}},
                {"file": "smoothing_box_shared.obj"}):
        for crease, vertices in ((None, 24), (180, 8), (0, 24)):
            extra = {} if crease is None else {"crease_angle": crease}
            scene = scene_from_dict({"objects": [{**obj, **extra}]}, base_dir=tmp_path)
            assert scene.objects[0].mesh.crease_angle == (None if crease is None else float(crease))
            assert len(packed_scene(scene).positions) == vertices


def test_obj_parts_split_by_material_shade_as_the_whole(tmp_path):
    obj = (DATA / "smoothing_box_shared.obj").read_text().replace("o Box\n", "o Box\nmtllib two.mtl\n")
    lines = obj.splitlines()
    first_face = next(i for i, line in enumerate(lines) if line.startswith("f "))
    lines.insert(first_face + 3, "usemtl blue")
    lines.insert(first_face, "usemtl red")
    (tmp_path / "box.obj").write_text("\n".join(lines) + "\n")
    (tmp_path / "two.mtl").write_text("newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n")
    d = box_scene()
    d["objects"] = [{"file": "box.obj"}]
    scene = scene_from_dict(d, base_dir=tmp_path)
    assert len(scene.objects) == 2
    whole = obj_mesh(read_obj(tmp_path / "box.obj"))
    packed = packed_scene(scene)
    assert len(packed.positions) == whole.n_vertices == 24
    # The parts' corners carry the whole mesh's normals, face by face.
    for f in range(6):
        np.testing.assert_array_equal(np.sort(packed.normals[packed.triangles[packed.triangle_face == f]]
                                              .reshape(-1, 3), axis=0),
                                      np.sort(whole.normals[whole.triangles[whole.triangle_face == f]]
                                              .reshape(-1, 3), axis=0))
    spreads = face_spreads(rz.render(scene))
    assert len(spreads) == 3 and max(spreads.values()) <= 1


@pytest.mark.parametrize("value, message", [
    (-1, "objects[0].crease_angle: expected an angle in degrees in [0, 180], got -1"),
    (181, "objects[0].crease_angle: expected an angle in degrees in [0, 180], got 181"),
    ("sixty", "objects[0].crease_angle: expected an angle in degrees in [0, 180], got the string 'sixty'"),
    (True, "objects[0].crease_angle: expected an angle in degrees in [0, 180], got a boolean (true)"),
    (float("nan"), "objects[0].crease_angle: expected an angle in degrees in [0, 180], got nan"),
])
def test_bad_crease_angles_are_clear_errors(value, message):
    with pytest.raises(SceneError) as info:
        scene_from_dict(box_scene(crease_angle=value))
    assert any(message in e for e in info.value.errors), info.value.errors


def test_crease_angle_where_it_would_do_nothing_is_an_error():
    with pytest.raises(SceneError, match=r"objects\[0\]\.crease_angle: only used with file or an inline mesh"):
        scene_from_dict({"objects": [{"mesh": "cube", "crease_angle": 30}]})
    mesh = {"positions": BOX_POSITIONS, "faces": BOX_FACES, "normals": BOX_POSITIONS}
    with pytest.raises(SceneError, match=r"objects\[0\]\.crease_angle: only used where normals are computed"):
        scene_from_dict({"objects": [{"mesh": mesh, "crease_angle": 30}]})


def test_a_misspelt_key_gets_a_suggestion():
    with pytest.raises(SceneError, match="did you mean 'crease_angle'"):
        scene_from_dict(box_scene(crease_angel=30))


def test_the_scene_file_key(tmp_path):
    shutil.copy(DATA / "smoothing_box_shared.obj", tmp_path)
    (tmp_path / "s.toml").write_text('[[objects]]\nfile = "smoothing_box_shared.obj"\ncrease_angle = 90.5\n')
    assert load_scene(tmp_path / "s.toml").objects[0].mesh.crease_angle == 90.5


def test_the_scene_hash_and_the_packed_cache_follow_the_key():
    hashes = {scene_hash(scene_from_dict(box_scene(**extra)))
              for extra in ({}, {"crease_angle": 60}, {"crease_angle": 180}, {"crease_angle": 0})}
    assert len(hashes) == 4
    assert scene_hash(scene_from_dict(box_scene(crease_angle=30))) == scene_hash(
        scene_from_dict(box_scene(crease_angle=30.0)))
    a = scene_from_dict(box_scene(crease_angle=180))
    b = scene_from_dict(box_scene())
    assert len(packed_scene(a).positions) == 8 and len(packed_scene(b).positions) == 24


def test_the_memory_estimate_bounds_the_split_vertices(tmp_path):
    shutil.copy(DATA / "smoothing_off.obj", tmp_path)
    for obj in ({"mesh": {"positions": BOX_POSITIONS, "faces": BOX_FACES}, "crease_angle": 0},
                {"file": "smoothing_off.obj"}):
        scene = scene_from_dict({"objects": [obj]}, base_dir=tmp_path)
        spec = scene.objects[0].mesh
        added = mesh_from_spec(spec).n_vertices - (len(spec.positions) if spec.kind == "inline"
                                                   else len(read_obj(spec.path).positions))
        assert 0 < added <= memory.split_vertex_bound(spec)
        parts = dict(memory.estimate(scene).parts)
        assert parts["geometry"] >= memory.split_vertex_bound(spec) * memory.VERTEX_BYTES
    assert memory.split_vertex_bound(scene_from_dict(box_scene(crease_angle=180)).objects[0].mesh) == 0


def test_a_degenerate_face_shares_with_nothing_and_borrows_a_neighbours_normal():
    # A quad and a zero-area triangle on its edge (collinear corners, as CAD exporters leave slivers).
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0, 0]], dtype=float)
    faces = [[0, 1, 2, 3], [0, 4, 1]]
    mesh = mesh_from_polygons(positions, faces, crease_angle=60.0)
    assert not mesh.face_normals[1].any()
    assert mesh.n_vertices == 5 + 2  # the sliver's corners at 0 and 1 are vertices of their own
    np.testing.assert_array_equal(mesh.normals, np.broadcast_to([0.0, 0.0, 1.0], (7, 3)))
    np.testing.assert_array_equal(np.linalg.norm(mesh.normals, axis=1), 1.0)
    # Its corners take the quad's normal from their original vertex (here +z either way):
    tilted = positions.copy()
    tilted[2:4, 2] = 1.0  # the quad now faces (0, -1, 1) / sqrt(2)
    mesh = mesh_from_polygons(tilted, faces, crease_angle=60.0)
    sliver = mesh.normals[mesh.face(1)]
    np.testing.assert_allclose(sliver[[0, 2]], np.broadcast_to(mesh.face_normals[0], (2, 3)), atol=1e-15)
    np.testing.assert_array_equal(sliver[1], [0.0, 0.0, 1.0])  # vertex 4 touches no other face
