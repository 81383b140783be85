"""The OpenGL peer: the same scene drawn by Mesa's llvmpipe through moderngl.

    peer = OpenGLPeer(threads=2)        # sets LP_NUM_THREADS before Mesa loads
    frame = peer.prepare(scene)          # a validated rasterizer Scene
    seconds = frame.draw()               # render + ctx.finish() + fbo.read()
    pixels = frame.pixels()              # (H, W, 3) uint8 sRGB (the default "rgba8" target), row 0 on top
    rgb = frame.image()                  # (H, W, 3) float64 linear RGB (the "rgba32f" target)
    frame.release()

What is shared with our renderer, by construction:

- geometry: `rasterizer.pack.pack_scene(scene)`'s world-space positions,
  unit normals and triangles (the same triangulation, the same order);
- camera: `view_from_world` and `clip_from_view` from
  `rasterizer.geometry.transforms` (gluLookAt, gluPerspective), uploaded as
  the modelview and projection matrices; normals go through the view's
  3x3 (rigid, so it is its own inverse transpose), as our pipeline does;
- light and material: the validated scene's values, the light position
  moved to eye space by the same view matrix.

The lighting is OpenGL 1.x fixed-function lighting with a local viewer,
written out in GLSL 330 (`rasterizer/shading/illumination.py` is the same
equation in NumPy/Numba):

  c = emission + ka * global_ambient
      + sum_i att_i (ka La_i + kd Ld_i max(N.L, 0) + ks Ls_i (N.H)^n [N.L > 0])
  att_i = 1 / (a0 + a1 d + a2 d^2) for point lights, 1 for directional ones

evaluated per fragment in eye space ("phong": position and normal
interpolated perspective-correctly, the normal renormalized) or per vertex
("gouraud": colours interpolated). Depth test GL_LESS on, face culling off
(our renderer culls nothing by default).

Two colour targets (`prepare(..., target=)`):

- "rgba8" (the default, what a user who writes a PNG renders into): the
  fragment shader clamps to [0, 1] and applies the sRGB curve of IEC
  61966-2-1, and the RGBA8 renderbuffer is read back as RGBA bytes, the
  format llvmpipe stores, so the read is a copy (`pixels()` drops alpha
  after the timing). This is llvmpipe at its fastest for a PNG: its
  fragment shaders run on 8-bit unorm colour, and reading RGB instead of
  RGBA converts every pixel on the way out.
- "rgba32f": linear radiance into an RGBA32F renderbuffer, read back as
  float RGB, for comparing images without 8-bit quantization (`image()`).

Timed per frame: clear + draw + `ctx.finish()` + `fbo.read()`. The vertex
and index buffers are uploaded once in `prepare` (what an OpenGL
application does with static geometry); our renderer packs the scene every
frame, which `benchmarks.performance` reports as its own stage.
"""

from __future__ import annotations

import os
import time

import numpy as np

MAX_LIGHTS = 8

_LIGHTING = """
#define MAX_LIGHTS %d
uniform int n_lights;
uniform vec4 light_position[MAX_LIGHTS];   // eye space; w = 0: directional, xyz toward the light
uniform vec3 light_ambient[MAX_LIGHTS];
uniform vec3 light_diffuse[MAX_LIGHTS];
uniform vec3 light_specular[MAX_LIGHTS];
uniform vec3 light_attenuation[MAX_LIGHTS];
uniform vec3 global_ambient;
uniform vec3 mat_emission;
uniform vec3 mat_ambient;
uniform vec3 mat_diffuse;
uniform vec3 mat_specular;
uniform float mat_shininess;

vec3 illuminate(vec3 p, vec3 n) {
    vec3 c = mat_emission + mat_ambient * global_ambient;
    float len_n = length(n);
    n = len_n > 0.0 ? n / len_n : vec3(0.0);
    vec3 v = -p / max(length(p), 1e-30);             // local viewer: toward the eye at the origin
    for (int i = 0; i < n_lights; ++i) {
        vec3 l;
        float att = 1.0;
        if (light_position[i].w == 0.0) {
            l = light_position[i].xyz;
        } else {
            l = light_position[i].xyz - p;
            float d = length(l);
            l /= max(d, 1e-30);
            vec3 a = light_attenuation[i];
            att = 1.0 / max(a.x + a.y * d + a.z * d * d, 1e-9);
        }
        float n_dot_l = dot(n, l);
        vec3 h = l + v;
        h /= max(length(h), 1e-30);
        float spec = n_dot_l > 0.0 ? pow(clamp(dot(n, h), 0.0, 1.0), mat_shininess) : 0.0;
        c += att * (mat_ambient * light_ambient[i]
                    + mat_diffuse * light_diffuse[i] * max(n_dot_l, 0.0)
                    + mat_specular * light_specular[i] * spec);
    }
    return c;
}
""" % MAX_LIGHTS

_VERTEX_PHONG = """#version 330
uniform mat4 modelview;
uniform mat4 projection;
uniform mat3 normal_matrix;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_position;
out vec3 v_normal;
void main() {
    vec4 p = modelview * vec4(in_position, 1.0);
    v_position = p.xyz;
    v_normal = normal_matrix * in_normal;
    gl_Position = projection * p;
}
"""

# The output step of each colour target: linear radiance as is (RGBA32F), or
# clamped and sRGB-encoded for an 8-bit unorm target (IEC 61966-2-1).
_OUTPUT = {
    "rgba32f": """
vec4 output_color(vec3 c) { return vec4(c, 1.0); }
""",
    "rgba8": """
vec4 output_color(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 curve = 1.055 * pow(max(c, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    return vec4(mix(12.92 * c, curve, step(vec3(0.0031308), c)), 1.0);
}
""",
}
TARGETS = tuple(_OUTPUT)

_FRAGMENT_PHONG = """#version 330
in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;
""" + _LIGHTING + """%s
void main() {
    f_color = output_color(illuminate(v_position, v_normal));
}
"""

_VERTEX_GOURAUD = """#version 330
uniform mat4 modelview;
uniform mat4 projection;
uniform mat3 normal_matrix;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_color;
""" + _LIGHTING + """
void main() {
    vec4 p = modelview * vec4(in_position, 1.0);
    v_color = illuminate(p.xyz, normal_matrix * in_normal);
    gl_Position = projection * p;
}
"""

_FRAGMENT_GOURAUD = """#version 330
in vec3 v_color;
out vec4 f_color;
%s
void main() {
    f_color = output_color(v_color);
}
"""

SHADERS = {"phong": (_VERTEX_PHONG, _FRAGMENT_PHONG), "gouraud": (_VERTEX_GOURAUD, _FRAGMENT_GOURAUD)}

_CREATED_WITH: list[str | None] = []  # LP_NUM_THREADS of this process's context, once created


def _gl_matrix(m: np.ndarray) -> bytes:
    """A row-major NumPy matrix (acting on column vectors) as GLSL's column-major floats."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype="f4").tobytes()


class OpenGLPeer:
    """One standalone EGL context on Mesa (llvmpipe expected)."""

    def __init__(self, threads: int | None = None, require_llvmpipe: bool = True):
        if threads is not None:
            want = str(int(threads))
            if _CREATED_WITH and _CREATED_WITH[0] != want:
                raise RuntimeError(
                    f"an OpenGL context already exists with LP_NUM_THREADS={_CREATED_WITH[0]}; "
                    "Mesa reads it once per process: use a new process"
                )
            os.environ["LP_NUM_THREADS"] = want
        import moderngl

        self.moderngl = moderngl
        self.ctx = moderngl.create_standalone_context(backend="egl")
        _CREATED_WITH[:] = [os.environ.get("LP_NUM_THREADS")]
        self.renderer = self.ctx.info["GL_RENDERER"]
        self.version = self.ctx.info["GL_VERSION"]
        if require_llvmpipe and "llvmpipe" not in self.renderer:
            raise RuntimeError(f"expected Mesa llvmpipe, got GL_RENDERER={self.renderer!r}")
        self.threads = os.environ.get("LP_NUM_THREADS")
        self._programs = {}

    def describe(self) -> str:
        return f"{self.renderer}, OpenGL {self.version}, moderngl {self.moderngl.__version__}, LP_NUM_THREADS={self.threads}"

    def program(self, shading: str, target: str = "rgba8"):
        if shading not in SHADERS:
            raise ValueError(f"the OpenGL peer has no {shading!r} shading (only {', '.join(SHADERS)})")
        if target not in _OUTPUT:
            raise ValueError(f"the OpenGL peer has no {target!r} target (only {', '.join(TARGETS)})")
        if (shading, target) not in self._programs:
            vs, fs = SHADERS[shading]
            self._programs[shading, target] = self.ctx.program(vertex_shader=vs, fragment_shader=fs % _OUTPUT[target])
        return self._programs[shading, target]

    def prepare(self, scene, packed=None, target: str = "rgba8") -> "PeerFrame":
        """Upload the scene's packed geometry and set the uniforms of its camera,
        light and material, for colour target `target` (see the module docstring)."""
        from rasterizer.geometry.transforms import apply_directions, apply_points, clip_from_view, view_from_world
        from rasterizer.pack import pack_scene

        packed = pack_scene(scene) if packed is None else packed
        settings = scene.render
        if settings.samples != 1:
            raise ValueError("the OpenGL peer draws one sample per pixel (render.samples = 1)")
        used = np.unique(packed.triangle_material)
        if len(used) != 1:
            raise ValueError("the OpenGL peer draws one material per scene")
        mat = packed.materials[int(used[0])]
        if mat.model != "blinn-phong" or mat.opacity < 1.0:
            raise ValueError(f"the OpenGL peer draws opaque blinn-phong materials, not {mat.model!r}")
        if len(scene.lights) > MAX_LIGHTS:
            raise ValueError(f"the OpenGL peer takes at most {MAX_LIGHTS} lights")

        width, height = settings.width, settings.height
        view = view_from_world(scene.camera)
        projection = clip_from_view(scene.camera, width / height)
        prog = self.program(settings.shading, target)
        prog["modelview"].write(_gl_matrix(view))
        prog["projection"].write(_gl_matrix(projection))
        prog["normal_matrix"].write(_gl_matrix(view[:3, :3]))

        pos = np.zeros((MAX_LIGHTS, 4))
        amb, dif, spe = (np.zeros((MAX_LIGHTS, 3)) for _ in range(3))
        att = np.tile([1.0, 0.0, 0.0], (MAX_LIGHTS, 1))
        for i, light in enumerate(scene.lights):
            if light.type == "point":
                pos[i, :3] = apply_points(view, np.array([light.position]))[0]
                pos[i, 3] = 1.0
                att[i] = light.attenuation
            elif light.type == "directional":
                pos[i, :3] = -apply_directions(view[:3, :3], np.array([light.direction]))[0]
            else:
                raise ValueError(f"the OpenGL peer has no {light.type!r} lights")
            amb[i], dif[i], spe[i] = light.ambient, light.diffuse, light.specular
        prog["n_lights"].value = len(scene.lights)
        for name, arr in (("light_position", pos), ("light_ambient", amb), ("light_diffuse", dif),
                          ("light_specular", spe), ("light_attenuation", att)):
            prog[name].write(arr.astype("f4").tobytes())
        prog["global_ambient"].value = tuple(float(x) for x in scene.ambient)
        prog["mat_emission"].value = tuple(float(x) for x in mat.emission)
        prog["mat_ambient"].value = tuple(float(x) for x in mat.ambient)
        prog["mat_diffuse"].value = tuple(float(x) for x in mat.diffuse)
        prog["mat_specular"].value = tuple(float(x) for x in mat.specular)
        prog["mat_shininess"].value = float(mat.shininess)

        ctx = self.ctx
        vertices = np.ascontiguousarray(np.hstack([packed.positions, packed.normals]), dtype="f4")
        indices = np.ascontiguousarray(packed.triangles, dtype="u4")
        vbo = ctx.buffer(vertices.tobytes())
        ibo = ctx.buffer(indices.tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_position", "in_normal")], index_buffer=ibo,
                               index_element_size=4)
        color = ctx.renderbuffer((width, height), components=4, dtype="f1" if target == "rgba8" else "f4")
        depth = ctx.depth_renderbuffer((width, height))
        fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        background = tuple(float(x) for x in settings.background)
        if target == "rgba8":
            # The clear colour is written as is: encode it as the shader encodes fragments.
            from rasterizer.image.encode import srgb_encode

            background = tuple(float(x) for x in srgb_encode(np.clip(background, 0.0, 1.0)))
        return PeerFrame(self, vao, fbo, (vbo, ibo, vao, color, depth, fbo), width, height, background,
                         packed.n_triangles, target)


class PeerFrame:
    """One prepared scene: draw it, time it, read it back."""

    def __init__(self, peer: OpenGLPeer, vao, fbo, resources, width, height, background, n_triangles,
                 target: str = "rgba8"):
        self.peer, self.vao, self.fbo = peer, vao, fbo
        self.target = target
        self._resources = resources
        self.width, self.height = width, height
        self.background = background
        self.n_triangles = n_triangles
        self.last = None
        self.read_seconds = float("nan")  # the fbo.read() part of the last draw()

    def draw(self) -> float:
        """Seconds for one frame: clear, draw, ctx.finish(), fbo.read() (RGBA bytes or float RGB)."""
        ctx = self.peer.ctx
        start = time.perf_counter()
        self.fbo.use()
        ctx.enable(self.peer.moderngl.DEPTH_TEST)
        ctx.disable(self.peer.moderngl.CULL_FACE)
        ctx.depth_func = "<"
        self.fbo.clear(*self.background, 1.0, depth=1.0)
        self.vao.render(self.peer.moderngl.TRIANGLES)
        ctx.finish()
        drawn = time.perf_counter()
        if self.target == "rgba8":
            self.last = self.fbo.read(components=4, dtype="f1")
        else:
            self.last = self.fbo.read(components=3, dtype="f4")
        end = time.perf_counter()
        self.read_seconds = end - drawn
        return end - start

    def image(self) -> np.ndarray:
        """The last frame of an "rgba32f" target (drawing one if none yet) as
        (H, W, 3) float64 linear RGB, row 0 on top."""
        if self.target != "rgba32f":
            raise ValueError("image() reads linear radiance: prepare the frame with target='rgba32f'")
        if self.last is None:
            self.draw()
        rgb = np.frombuffer(self.last, dtype="f4").reshape(self.height, self.width, 3)
        return rgb[::-1].astype(np.float64)

    def pixels(self) -> np.ndarray:
        """The last frame of an "rgba8" target (drawing one if none yet) as
        (H, W, 3) uint8 sRGB, row 0 on top."""
        if self.target != "rgba8":
            raise ValueError("pixels() reads bytes: prepare the frame with target='rgba8'")
        if self.last is None:
            self.draw()
        rgba = np.frombuffer(self.last, dtype=np.uint8).reshape(self.height, self.width, 4)
        return np.ascontiguousarray(rgba[::-1, :, :3])

    def release(self) -> None:
        for r in reversed(self._resources):
            r.release()
        self._resources = ()
