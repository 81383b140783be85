"""Area lights as fixed sets of point emitters: the sample pattern and the sample lights.

Seed 001_6545eaca3e1f0f5a.txt ("Light Sources": the distributed (area) light
source; "Shadows": umbra and penumbra, soft shadows). An emitter of radiance L
(the light's colour times its intensity), area A and unit normal n_e lights a
point p with the irradiance

    E(p) = integral over the emitter of  L cos(theta_e) cos(theta_p) / d^2  dA

(theta_e between n_e and the direction to p, theta_p between p's normal and
the direction to the emitter point, d their distance). It is estimated by N
fixed sample points y_k spread evenly over the emitter:

    E(p) ~ sum_k (L A / N) cos(theta_e,k) cos(theta_p,k) / d_k^2

which is exactly N spotlights of colour L A / N at y_k, pointing along n_e,
with a 90-degree cutoff and exponent 1 (their spot factor is
max(cos theta_e, 0): one-sided, only the half-space in front is lit) and
attenuation (0, 0, 1) (1 / d^2; an area light's default). So an area light
needs no kernel of its own: validation replaces it by its sample lights,
and every path (rasterized, ray cast, explain, term AOVs) lights them as it
lights any spot. Shadows follow: each sample casts one shadow map (or one
shadow ray per point in the ray cast), and averaging N hard shadows gives
the umbra (no sample seen) and the penumbra (some seen).

The pattern is a Hammersley set shifted to cell centres, the same for every
render (no random numbers, so the bytes never vary): sample k of N is
(u, v) = ((k + 1/2) / N, phi_2(k) + 1/(2N)) in the unit square, phi_2 the
base-2 radical inverse. For N a power of two each row and each column of an
N x N grid holds exactly one sample (stratified in both axes); for any N it
is a low-discrepancy set, so the estimate converges about as 1/N for the
smooth unshadowed integrand. A rectangle maps (u, v) linearly onto its
sides; a disk by Shirley and Chiu's concentric map, which keeps areas, so
every sample weighs A / N on both shapes.
"""

from __future__ import annotations

import dataclasses
import math

from rasterizer.scene.schema import Light

AREA_SHAPES = ("rectangle", "disk")
#: Samples per area light: the default, and the most a scene may ask for (each
#: sample is a light-table row, and a shadow map when the light casts shadows).
AREA_SAMPLES_DEFAULT = 16
AREA_SAMPLES_MAX = 256
#: The side of each sample's shadow map unless the light says (`shadow_map_size`):
#: N maps of 512^2 are N / 4 maps of the default 1024^2.
AREA_SHADOW_MAP_SIZE = 512
#: An area light's default attenuation: the inverse square of the integrand.
AREA_ATTENUATION = (0.0, 0.0, 1.0)


def radical_inverse_2(k: int) -> float:
    """phi_2(k): k's binary digits mirrored about the point (0.b0 b1 b2 ...)."""
    out, scale = 0.0, 0.5
    while k:
        if k & 1:
            out += scale
        k >>= 1
        scale *= 0.5
    return out


def unit_square_samples(n: int) -> list[tuple[float, float]]:
    """The N points of the pattern in [0, 1)^2 (see the module doc)."""
    return [((k + 0.5) / n, radical_inverse_2(k) + 0.5 / n) for k in range(n)]


def concentric_disk(u: float, v: float) -> tuple[float, float]:
    """Shirley and Chiu's area-preserving map of the unit square onto the unit disk."""
    a, b = 2.0 * u - 1.0, 2.0 * v - 1.0
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    if abs(a) > abs(b):
        r, phi = a, (math.pi / 4.0) * (b / a)
    else:
        r, phi = b, math.pi / 2.0 - (math.pi / 4.0) * (a / b)
    return r * math.cos(phi), r * math.sin(phi)


def emitter_frame(normal, tangent=None):
    """Unit (tangent, bitangent, normal) of an emitter: the tangent (the
    rectangle's first side) is `tangent`, else the world axis farthest from
    the normal, made perpendicular to the normal; bitangent = normal x tangent."""
    n = _unit(normal)
    if tangent is None:
        k = min(range(3), key=lambda i: abs(n[i]))
        tangent = tuple(1.0 if i == k else 0.0 for i in range(3))
    t0 = tuple(float(x) for x in tangent)
    dot = sum(a * b for a, b in zip(t0, n))
    t = _unit(tuple(a - dot * b for a, b in zip(t0, n)))
    b = (n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0])
    return t, b, n


def _unit(v):
    length = math.sqrt(sum(float(x) * float(x) for x in v))
    return tuple(float(x) / length for x in v)


def emitter_points(shape: str, position, normal, n: int, *, size=None, radius=None, tangent=None):
    """(world-space sample points, emitter area) of an emitter centred at `position`."""
    t, b, _ = emitter_frame(normal, tangent)
    c = tuple(float(x) for x in position)
    points = []
    if shape == "rectangle":
        w, h = float(size[0]), float(size[1])
        area = w * h
        for u, v in unit_square_samples(n):
            s, r = (u - 0.5) * w, (v - 0.5) * h
            points.append(tuple(c[i] + s * t[i] + r * b[i] for i in range(3)))
    else:
        area = math.pi * float(radius) ** 2
        for u, v in unit_square_samples(n):
            x, y = concentric_disk(u, v)
            s, r = x * float(radius), y * float(radius)
            points.append(tuple(c[i] + s * t[i] + r * b[i] for i in range(3)))
    return points, area


def sample_lights(index: int, shape: str, position, normal, samples: int, *, size=None, radius=None, tangent=None,
                  ambient=(0.0, 0.0, 0.0), diffuse=(1.0, 1.0, 1.0), specular=(1.0, 1.0, 1.0),
                  attenuation=AREA_ATTENUATION, shadows=None, shadow_map_size=None) -> tuple[Light, ...]:
    """The N spotlights that stand for area light `index` of [[lights]]
    (the colours are its radiance; each sample carries radiance times A / N)."""
    points, area = emitter_points(shape, position, normal, samples, size=size, radius=radius, tangent=tangent)
    weight = area / samples
    n = _unit(normal)
    scaled = [tuple(weight * x for x in c) for c in (ambient, diffuse, specular)]
    base = Light(type="spot", direction=n, ambient=scaled[0], diffuse=scaled[1], specular=scaled[2],
                 attenuation=tuple(float(x) for x in attenuation), cutoff=90.0, exponent=1.0, shadows=shadows,
                 area_light=index, area_samples=samples, shadow_map_size=shadow_map_size)
    return tuple(dataclasses.replace(base, position=p, area_sample=k) for k, p in enumerate(points))
