"""[camera]: projection, placement (position, look_at, up), field of view or height, near and far planes."""

from __future__ import annotations

from typing import Any

import numpy as np

from rasterizer.scene.checks import INVALID, MISSING, Validator, describe, fmt_num, fmt_vec
from rasterizer.scene.schema import PROJECTIONS, Camera
from rasterizer.scene.world_range import point as world_point, unit_direction

CAMERA_KEYS = ("projection", "position", "look_at", "up", "fov", "height", "near", "far")
#: A scene file's camera without near and far: both fit the scene (`plan.fit_clip_planes`).
FIT_BOTH = ("near", "far")


def check_camera(v: Validator, value: object) -> Camera:
    """[camera]; the defaults for a missing table, and for each key that is missing or wrong.

    Besides each key's own range: near < far (and near > 0 for a perspective
    camera), look_at apart from position, and up not parallel to the view.
    """
    if value is MISSING:
        return Camera(fit=FIT_BOTH)
    path = ("camera",)
    t = v.table(value, path, CAMERA_KEYS)
    if t is None:
        return Camera()
    # Planes the scene does not set are widened at render time to contain it.
    kw: dict[str, Any] = {"fit": tuple(k for k in ("near", "far") if k not in t)}
    if "projection" in t:
        kw["projection"] = v.enum(t["projection"], path + ("projection",), PROJECTIONS)
    for key in ("position", "look_at"):
        if key in t:
            kw[key] = world_point(v, t[key], path + (key,))
    if "up" in t:
        kw["up"] = v.vec3(t["up"], path + ("up",), nonzero=True)
    if "fov" in t:
        kw["fov"] = v.number(t["fov"], path + ("fov",), lo=0, hi=180, lo_open=True, hi_open=True)
    if "height" in t:
        kw["height"] = v.number(t["height"], path + ("height",), lo=0, lo_open=True)
    for key in ("near", "far"):
        if key in t:
            kw[key] = v.number(t[key], path + (key,))

    defaults = Camera()
    val = {k: kw.get(k, getattr(defaults, k)) for k in CAMERA_KEYS}
    perspective = val["projection"] == "perspective"
    near, far = val["near"], val["far"]
    if perspective and near is not INVALID and near <= 0:
        kw["near"] = near = v.fail(
            path + ("near",), "a number > 0 for a perspective camera", t.get("near", near)
        )
    if near is not INVALID and far is not INVALID and not near < far:
        raw_near, raw_far = t.get("near", near), t.get("far", far)
        if "far" in t or "near" not in t:
            v.fail(path + ("far",), f"a number > near ({fmt_num(raw_near)})", raw_far)
        else:
            v.fail(path + ("near",), f"a number < far ({fmt_num(raw_far)})", raw_near)
        kw.pop("far", None)
    pos, at, up = val["position"], val["look_at"], val["up"]
    if pos is not INVALID and at is not INVALID:
        with np.errstate(all="ignore"):  # overflow is reported below, not warned about
            view = np.subtract(at, pos)
        if not np.isfinite(view).all():
            v.fail(path + ("look_at",), "a point within float range of camera.position",
                   val["look_at"], got_text=fmt_vec(val["look_at"]))
        elif not view.any():
            key = "look_at" if "look_at" in t or "position" not in t else "position"
            other = "position" if key == "look_at" else "look_at"
            v.fail(
                path + (key,),
                f"a point different from camera.{other} {describe(t.get(other, val[other]))}",
                t.get(key, val[key]),
            )
        elif up is not INVALID:
            cross = np.cross(unit_direction(view), unit_direction(up))
            if np.linalg.norm(cross) < 1e-9:
                key = "up" if "up" in t else "look_at" if "look_at" in t else "position"
                v.fail(
                    path + (key,),
                    "camera.up not parallel to the view direction "
                    f"(look_at - position = {fmt_vec(view.tolist())})",
                    val[key],
                    got_text=f"up = {describe(t.get('up', up))}",
                )
    return Camera(**{k: x for k, x in kw.items() if x is not INVALID})
