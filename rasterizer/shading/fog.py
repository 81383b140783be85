"""Fog and depth cueing: the leaf math of the fog factor f(d) (seeds 000, 003).

Seed 000 ("Depth Cueing / Illumination"): a linear fade between a front
distance f and a back distance b, d the distance from the viewer, "applied to
diffuse and specular terms only". Seed 003 ("Illumination"): depth cueing
multiplies the intensity by a factor that is a function of the depth, so
nearer points are more intense. OpenGL 1.x fog (GL_FOG_MODE) has the same
linear fade plus two exponentials, and blends the fragment colour toward a
fog colour. The three factors, all in [0, 1] and non-increasing in d:

  linear  f = (back - d) / (back - front), clamped to [0, 1]
          (f = 1 at or before `front`, 0 at or beyond `back`)
  exp     f = exp(-density d)
  exp2    f = exp(-(density d)^2)

d is the eye distance |p_view|, the radial distance from the eye at the view
space origin: the distance OpenGL's specification names (implementations
may approximate it by |z_eye|; the radial one does not change as the camera
turns, so a fogged object does not brighten toward the image edges).

How f is used (`illumination.illuminate`):

  blend  c' = f c + (1 - f) fog_color           OpenGL's fog, GL_FOG_COLOR
  cue    the diffuse and specular terms of every light are multiplied by f;
         emission and ambient are not (seed 000's depth cueing)

Written with arithmetic and ufuncs only (scalars in Numba kernels, arrays on
the NumPy path); `fog_factor` branches only on the scalar mode.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit

#: Fog modes in the packed environment table (`shading.tables`).
FOG_NONE, FOG_LINEAR, FOG_EXP, FOG_EXP2 = 0, 1, 2, 3
FOG_MODE_TAGS = {"linear": FOG_LINEAR, "exp": FOG_EXP, "exp2": FOG_EXP2}
#: How the factor is applied.
FOG_BLEND, FOG_CUE = 0, 1
FOG_APPLY_TAGS = {"blend": FOG_BLEND, "cue": FOG_CUE}
#: `fog_linear`'s floor on back - front (front == back would divide by 0),
#: and its value in float32 shading (`shading.float32`), where 1e-300 is 0.
SPAN_FLOOR = 1e-300
FLOAT32_VALUES = {"SPAN_FLOOR": np.finfo(np.float32).tiny}


@jit
def eye_distance(px, py, pz):
    """d = |p_view|: the fog distance of a view-space point (eye at the origin)."""
    return np.sqrt(px * px + py * py + pz * pz)


@jit
def fog_linear(d, front, back):
    """Seed 000's linear fade, OpenGL's GL_LINEAR: (back - d) / (back - front)
    clamped to [0, 1]. The span is floored so front == back cannot divide by 0."""
    f = (back - d) / np.maximum(back - front, SPAN_FLOOR)
    return np.minimum(np.maximum(f, 0.0), 1.0)


@jit
def fog_exp(d, density):
    """OpenGL's GL_EXP: exp(-density d); 1 at d = 0."""
    return np.minimum(np.exp(-density * np.maximum(d, 0.0)), 1.0)


@jit
def fog_exp2(d, density):
    """OpenGL's GL_EXP2: exp(-(density d)^2); 1 at d = 0, flat there."""
    x = density * np.maximum(d, 0.0)
    return np.exp(-(x * x))


@jit
def fog_factor(d, mode, front, back, density):
    """The fog factor f(d) in [0, 1] of the mode's formula; 1 (no fog) for FOG_NONE."""
    if mode == FOG_LINEAR:
        return fog_linear(d, front, back)
    if mode == FOG_EXP:
        return fog_exp(d, density)
    if mode == FOG_EXP2:
        return fog_exp2(d, density)
    return d * 0.0 + 1.0


@jit
def fog_blend(c, f, fog_c):
    """OpenGL's fog blend c' = f c + (1 - f) fog_c: c at f = 1, the fog colour at f = 0."""
    return f * c + (1.0 - f) * fog_c
