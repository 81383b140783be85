"""What a user is told before looking at the image (issue 18, item 4, in part):
clip planes that cut objects away, a scene without lights, and the default
camera of an OBJ rendered on its own, which never sees a flat model edge-on."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.cli import main
from rasterizer.plan import plan, view_warnings
from rasterizer.scene.obj_scene import scene_dict_from_obj

LIGHT = [{"type": "point", "position": [2, 3, 4]}]


def _scene(camera, objects, lights=LIGHT):
    return rz.scene_from_dict({"camera": camera, "lights": lights, "objects": objects,
                               "render": {"width": 48, "height": 36}})


def test_an_object_beyond_the_far_plane_is_named_with_its_depth():
    scene = _scene({"position": [0, 0, 160], "look_at": [0, 0, 0], "far": 100},
                   [{"mesh": "sphere", "name": "ball"}, {"mesh": "sphere", "transform": {"translate": [0, 0, 150]}}])
    (warning,) = view_warnings(scene)  # the nearer sphere, 10 units from the eye, is inside
    assert warning.startswith("camera.far = 100 cuts ball away entirely: it lies 15")
    assert warning.endswith(" to 161 along the view; set camera.near and camera.far to contain it")
    assert warning in plan(scene).warnings
    # ... and the render shows nothing of it, as the warning says.
    r = rz.render(scene)
    assert (r.face >= 0).sum() > 0 and not np.isin(0, r.face)


def test_a_partly_cut_object_gets_the_share_of_its_depth_cut():
    scene = _scene({"position": [0, 0, 10], "look_at": [0, 0, 0], "near": 9.5, "far": 50},
                   [{"mesh": "sphere", "name": "ball"}])
    (warning,) = view_warnings(scene)
    # The bounding sphere (about the vertices' box centre) is a bound: "up to".
    assert warning.startswith("the clip planes may cut up to 2") and "% of ball's depth: its bounds reach 0.5" in warning
    assert "in front of camera.near = 9.5; set camera.near and camera.far" in warning


def test_unset_clip_planes_widen_to_contain_the_scene_after_the_camera_moves():
    from rasterizer.plan import fit_clip_planes

    ball = [{"mesh": "sphere", "name": "ball", "transform": {"scale": 20}}]
    scene = _scene({"position": [0, 0, 160], "look_at": [0, 0, 0]}, ball)
    assert scene.camera.fit == ("near", "far")
    assert view_warnings(scene) == []
    fitted = fit_clip_planes(scene).camera
    assert fitted.near == 0.1 and 180 < fitted.far < 182  # widened, never narrowed
    assert (rz.render(scene).face >= 0).sum() > 50
    # Moved by an override, the camera keeps the model: the planes fit after overrides.
    moved = rz.scene_from_dict({"camera": {"position": [0, 0, 30]}, "objects": ball, "lights": LIGHT,
                                "render": {"width": 48, "height": 36}})
    assert (rz.render(moved, width=48).face >= 0).sum() > 50
    far_away = dataclasses.replace(moved, camera=dataclasses.replace(moved.camera, position=(0.0, 0.0, 400.0)))
    assert (rz.render(far_away).face >= 0).sum() > 5
    # Planes the scene sets are kept, and say what they cut.
    pinned = _scene({"position": [0, 0, 160], "look_at": [0, 0, 0], "near": 0.1, "far": 100}, ball)
    assert fit_clip_planes(pinned) is pinned and (rz.render(pinned).face >= 0).sum() == 0


def test_objects_inside_the_clip_planes_and_a_lit_scene_get_no_warning():
    scene = _scene({"position": [0, 0, 5], "look_at": [0, 0, 0]}, [{"mesh": "sphere"}, {"mesh": "cube"}])
    assert view_warnings(scene) == []


def test_a_scene_without_lights_is_told_it_shows_only_the_ambient_light(tmp_path, capsys):
    scene = _scene({"position": [0, 0, 5]}, [{"mesh": "sphere"}], lights=[])
    (warning,) = view_warnings(scene)
    assert warning.startswith("the scene has no lights: only the global ambient light (0.2, 0.2, 0.2)")
    # OpenGL's behaviour, kept: the sphere is flat, one colour where covered.
    r = rz.render(scene)
    covered = r.face >= 0
    assert covered.sum() > 100 and np.ptp(r.rgb[covered], axis=0).max() == 0.0
    path = tmp_path / "dark.toml"
    path.write_text('[[objects]]\nmesh = "sphere"\n')
    assert main(["check", str(path)]) == 0
    assert "warning: the scene has no lights" in capsys.readouterr().err


def _flat_obj(path, axis: int):
    """A 2 x 1 rectangle in the plane where coordinate `axis` is 0."""
    corners = np.array([[-1, -0.5], [1, -0.5], [1, 0.5], [-1, 0.5]])
    pts = np.insert(corners, axis, 0.0, axis=1)
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in pts) + "f 1 2 3 4\nf 4 3 2 1\n")
    return path


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_the_default_obj_camera_sees_a_flat_model_in_any_axis_plane(tmp_path, axis):
    path = _flat_obj(tmp_path / "flat.obj", axis)
    d = scene_dict_from_obj(path)
    d["render"].update(width=64, height=48)
    r = rz.render(rz.scene_from_dict(d, base_dir=tmp_path))
    assert (r.face >= 0).mean() > 0.1  # seen face-on enough to fill a tenth of the frame


def test_a_model_of_ordinary_proportions_keeps_the_front_view(tmp_path):
    path = tmp_path / "box.obj"
    pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in pts) + "f 1 2 4 3\n")
    d = scene_dict_from_obj(path)
    position, look_at = np.array(d["camera"]["position"]), np.array(d["camera"]["look_at"])
    direction = (position - look_at) / np.linalg.norm(position - look_at)
    np.testing.assert_allclose(direction, [0.0, np.sin(np.radians(20.0)), np.cos(np.radians(20.0))], atol=1e-12)
