"""The fixed conventions of DESIGN section 3, defined once.

Every module that needs one of these numbers imports it from here; a change
to a convention is a change to this file and to docs/architecture.md.
"""

#: Screen positions are snapped to 1/2**SUBPIXEL_BITS of a pixel before
#: triangle setup (8 sub-pixel bits, as D3D11 and Vulkan hardware do).
SUBPIXEL_BITS = 8
#: Fixed-point units per pixel.
SUBPIXEL_SCALE = 1 << SUBPIXEL_BITS
#: A pixel's sample sits at its centre: pixel (i, j) samples (i + 0.5, j + 0.5),
#: half a pixel in fixed-point units.
PIXEL_CENTER_FIXED = SUBPIXEL_SCALE // 2

#: Guard band: clip space x and y are clipped to |x| <= GUARD_BAND * w so that
#: snapped screen coordinates stay far inside the range where int64 edge
#: functions cannot overflow (|coordinate| < 2**(20+8) fixed-point units, so a
#: product of two differences stays below 2**58).
GUARD_BAND = 64.0
#: Largest image side the guard band above is safe for.
MAX_IMAGE_SIDE = 1 << 13

#: Window depth: NDC z in [-1, 1] maps to [0, 1], smaller is nearer (the
#: viewport map of `frontend.screen_math.viewport`). The depth of a pixel
#: nothing covers:
DEPTH_EMPTY = float("inf")
#: The face / triangle id of a pixel nothing covers.
NO_FACE = -1

#: World range: every point of a scene (camera, lights, translations, mesh
#: positions after their transform) has coordinates within +-MAX_COORDINATE
#: scene units, and every scale factor has a magnitude in
#: [1 / MAX_COORDINATE, MAX_COORDINATE]. Within it every product the
#: pipeline forms (squared lengths, cross products, the normal matrix's
#: cofactors, the projection) stays far from float64 overflow and underflow,
#: and a unit of detail is still resolved at the far edge (float64 spacing
#: at 1e15 is 0.125). Validation rejects what lies outside
#: (`scene.world_range`); docs/reliability.md.
MAX_COORDINATE = 1e15
