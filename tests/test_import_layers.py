"""The package's import graph, read from the source (ast): no import circle
anywhere, and no import from a lower layer to a higher one.

Layers, bottom to top (DESIGN section 2, docs/architecture.md "Layers"):
base (conventions, the jit helpers, the frame buffers, the lazy package root, and the
polygon-mesh math that the OBJ import and geometry share) -> scene ->
geometry -> front end -> visibility -> shading -> image -> pipeline (plan,
passes, warm-up, result) -> cli. Every import counts, including the ones
inside functions: a lazy import is still a dependency."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rasterizer"

#: Module-name prefixes and their layer; the longest matching prefix decides.
LAYERS = {
    "rasterizer": 0,
    "rasterizer.conventions": 0,
    "rasterizer.jit": 0,
    "rasterizer.frame_buffers": 0,  # per-frame arrays that visibility, shading and image allocate
    "rasterizer.overrides": 0,  # key-path overrides of a scene dict (the CLI, sweeps, animation)
    "rasterizer.quoting": 0,  # short, escaped excerpts of user text in messages
    "rasterizer.system_memory": 0,  # how much memory the process may still take (stdlib only)
    "rasterizer.interrupts": 0,  # signals as exceptions, sections they must not split (stdlib only)
    "rasterizer.file_locks": 0,  # advisory locks between processes sharing a Numba cache (stdlib only)
    # Polygon-mesh math (Mesh, its assembly, Newell normals, triangulation):
    # it imports nothing above the base, and the OBJ import of the scene
    # layer needs whole-mesh normals from it.
    "rasterizer.geometry.mesh": 0,
    "rasterizer.geometry.assemble": 0,
    "rasterizer.geometry.normals": 0,
    "rasterizer.geometry.creases": 0,  # which corners share a vertex normal (smoothing groups, crease angle)
    "rasterizer.geometry.triangulate": 0,
    "rasterizer.geometry.polygon_crossings": 0,  # the scene validation rejects self-crossing faces
    "rasterizer.geometry.seams": 0,  # the OBJ import splits vertices at texture seams
    "rasterizer.scene": 1,
    "rasterizer.geometry": 2,
    "rasterizer.pack": 2,
    "rasterizer.frontend": 3,
    "rasterizer.visibility": 4,
    "rasterizer.shading": 5,
    "rasterizer.image": 6,
    "rasterizer.plan": 7,
    "rasterizer.passes": 7,
    "rasterizer.warmup": 7,
    "rasterizer.result": 7,
    "rasterizer.pipeline": 7,
    "rasterizer.explain": 7,  # one pixel through the pipeline's front end, plan and shading inputs
    "rasterizer.jobs": 7,
    "rasterizer.background_compile": 7,
    "rasterizer.memory": 7,  # the memory budget: estimates a render from the validated scene
    "rasterizer.cli": 8,
    "rasterizer.__main__": 8,
}
LAYER_NAMES = ("base", "scene", "geometry", "front end", "visibility", "shading", "image", "pipeline", "cli")


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in its body)."""
    modules = {module_name(p, root): p for p in root.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: resolve against this module's package
                    base = name.split(".") if is_package else name.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                targets.add(stem)
                # `from package import module` imports the module.
                targets.update(f"{stem}.{alias.name}" for alias in node.names)
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def layer_of(module: str) -> int:
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYERS:
            return LAYERS[prefix]
    raise KeyError(module)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    return sorted(
        f"{a} ({LAYER_NAMES[layer_of(a)]}) imports {b} ({LAYER_NAMES[layer_of(b)]})"
        for a, targets in graph.items() for b in targets if layer_of(b) > layer_of(a)
    )


def test_the_graph_is_read_from_the_source():
    graph = import_graph(PACKAGE)
    assert len(graph) > 60
    assert "rasterizer.frontend.screen" in graph["rasterizer.passes.prepare"]
    assert "rasterizer.shading.shade" in graph["rasterizer.passes.opaque_pass"]


def test_every_module_has_a_layer():
    for module in import_graph(PACKAGE):
        layer_of(module)


def test_no_import_circle():
    assert cycles(import_graph(PACKAGE)) == []


def test_no_import_from_a_lower_layer_to_a_higher_one():
    assert upward_imports(import_graph(PACKAGE)) == []


@pytest.mark.parametrize("source, circle", [
    ({"a.py": "import pkg.b", "b.py": "from pkg import c", "c.py": "def f():\n    from pkg.a import x"}, True),
    ({"a.py": "import pkg.b", "b.py": "from . import c", "c.py": "import os"}, False),
    ({"a.py": "from .b import f", "b.py": "def g():\n    from .a import h"}, True),
])
def test_the_checker_finds_circles_through_lazy_and_relative_imports(tmp_path, source, circle):
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "__init__.py").write_text("")
    for name, text in source.items():
        (root / name).write_text(text)
    assert bool(cycles(import_graph(root))) == circle


def test_the_checker_finds_an_upward_import(tmp_path, monkeypatch):
    root = tmp_path / "rasterizer"
    (root / "scene").mkdir(parents=True)
    for init in (root / "__init__.py", root / "scene" / "__init__.py"):
        init.write_text("")
    (root / "scene" / "loader.py").write_text("def load():\n    from rasterizer.pipeline import render\n")
    (root / "pipeline.py").write_text("")
    found = upward_imports(import_graph(root))
    assert found == ["rasterizer.scene.loader (scene) imports rasterizer.pipeline (pipeline)"]
