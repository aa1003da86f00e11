"""The package's imports run one way: no circle between modules and no import against the flow.

The flow is scan -> pointcloud -> image + transform + evidence -> model -> decoder output -> core
polygons -> fitting -> writers; the pipeline (inference) composes the stages, evaluation and the
commands sit on top. Every ``frinet_cli`` import counts, at module level, inside a function or under
``TYPE_CHECKING``: a deferred import still ties the two modules together.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = "frinet_cli"
SOURCE = Path(__file__).resolve().parents[1] / "src" / PACKAGE

BASE = "base"
# Each layer, the top-level modules or packages of frinet_cli it holds, and the layers it may import (its
# own always). Read bottom to top; docs/architecture.md ("Imports") shows the same table.
LAYERS: dict[str, tuple[set[str], set[str]]] = {
    # errors, atomic writes, checks of paths and archives, JSON files, torch devices, the named choices
    BASE: ({"", "errors", "atomic", "checks", "jsonfile", "devices", "memory", "choices"}, set()),
    "core": ({"core"}, {BASE}),  # polygons, transforms, evidence, the floorplan: plain geometry in metres
    "pointcloud": ({"pointcloud"}, {BASE, "core"}),  # scan -> image + transform + evidence
    "model": ({"model"}, {BASE, "core"}),  # the network: image -> decoder output
    "checkpoints": ({"checkpoints"}, {BASE, "model"}),  # the trained network on disk
    "fitting": ({"fitting"}, {BASE, "core"}),  # network rooms + evidence -> rooms on the walls
    "writers": ({"writers"}, {BASE, "core"}),  # floorplan -> DXF, SVG, GeoJSON, ...
    "data": ({"data"}, {BASE, "core", "pointcloud"}),  # dataset folders, COCO polygons, training samples
    "synth": ({"synth"}, {BASE, "core", "pointcloud", "data"}),  # synthetic scans and their ground truth
    "training": ({"training"}, {BASE, "core", "data", "model", "checkpoints"}),
    # the pipeline: input -> evidence -> network -> fitting -> plan
    "inference": ({"inference"}, {BASE, "core", "pointcloud", "data", "model", "checkpoints", "fitting", "writers"}),
    "evaluation": ({"evaluation"}, {BASE, "core", "pointcloud", "data", "synth", "fitting", "writers", "inference"}),
    "commands": ({"commands", "cli"}, {"*"}),  # the CLI, on top of everything
}
# Packages whose import is heavy or fragile, and the only modules (or packages) that may import them.
THIRD_PARTY = {
    "torch": {"model", "checkpoints", "training", "inference", "devices", "data.dataset"},  # the torch Dataset
    "torchvision": {"model"},
    "open3d": {"pointcloud.open3d_lib"},  # imported in one place, so a missing system library is one error
}


@dataclass(frozen=True)
class Import:
    source: str  # importing module, relative to the package: "fitting.cells"; "" for the package itself
    target: str  # imported module (or the package a name comes from), relative likewise; a third party: "torch"
    line: int
    internal: bool


def modules(root: Path) -> dict[str, Path]:
    """Each module of the package under ``root``, by its dotted name relative to the package."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def imports(root: Path, package: str) -> list[Import]:
    """Every import statement of every module under ``root``, resolved to the package's modules."""
    known = modules(root)

    def module_of(name: str) -> str:  # "a.b.C" -> "a.b" when C is a name in module a.b
        while name and name not in known:
            name = name.rpartition(".")[0]
        return name

    found = []
    for source, path in known.items():
        here = source.split(".") if path.name == "__init__.py" else source.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: from .x import y
                    base = [package, *here[: len(here) - node.level + 1]]
                    origin = ".".join([*base, node.module] if node.module else base)
                else:
                    origin = node.module or ""
                names = [origin] + [f"{origin}.{alias.name}" for alias in node.names]
            else:
                continue
            targets = set()
            for name in names:
                if name == package or name.startswith(package + "."):
                    target = module_of(name[len(package) + 1 :])
                    if target != source:
                        targets.add((target, True))
                else:
                    targets.add((name.partition(".")[0], False))
            found += [Import(source, target, node.lineno, internal) for target, internal in sorted(targets)]
    return found


def cycles(edges: list[Import]) -> list[list[str]]:
    """Each circle of imports between modules, as one closed path through its strongly connected part."""
    graph = defaultdict(set)
    for edge in edges:
        if edge.internal:
            graph[edge.source].add(edge.target)
    order, low, stack, on_stack, parts = {}, {}, [], set(), []

    def visit(node: str) -> None:  # Tarjan's strongly connected components
        order[node] = low[node] = len(order)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in order:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], order[nxt])
        if low[node] == order[node]:
            part = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                part.add(member)
                if member == node:
                    break
            if len(part) > 1:
                parts.append(part)

    for node in sorted(graph):
        if node not in order:
            visit(node)
    return [_closed_path(graph, part) for part in parts]


def _closed_path(graph: dict[str, set[str]], part: set[str]) -> list[str]:
    """The shortest path from the part's first module back to itself, staying inside the part."""
    start = min(part)
    paths, seen = [[start]], {start}
    while paths:
        path = paths.pop(0)
        for nxt in sorted(graph[path[-1]] & part):
            if nxt == start:
                return [*path, start]
            if nxt not in seen:
                seen.add(nxt)
                paths.append([*path, nxt])
    raise AssertionError(f"no circle through {start}")  # a strongly connected part always has one


def layer_of(module: str, layers: dict[str, tuple[set[str], set[str]]]) -> str | None:
    top = module.partition(".")[0]
    return next((name for name, (members, _) in layers.items() if top in members), None)


def against_the_flow(edges: list[Import], layers: dict[str, tuple[set[str], set[str]]]) -> list[str]:
    """One line per import from a layer into one it may not import, or from a module in no layer."""
    found = []
    for edge in edges:
        if not edge.internal:
            continue
        source, target = layer_of(edge.source, layers), layer_of(edge.target, layers)
        if source is None or target is None:
            missing = edge.source if source is None else edge.target
            found.append(f"{missing or PACKAGE}: in no layer of LAYERS")
        elif source != target and "*" not in layers[source][1] and target not in layers[source][1]:
            found.append(f"{edge.source}:{edge.line} imports {edge.target} ({source} may not import {target})")
    return sorted(set(found))


def third_party_outside(edges: list[Import], allowed: dict[str, set[str]]) -> list[str]:
    found = []
    for edge in edges:
        places = allowed.get(edge.target)
        if edge.internal or places is None:
            continue
        if not any(edge.source == place or edge.source.startswith(place + ".") for place in places):
            found.append(f"{edge.source}:{edge.line} imports {edge.target} (only {', '.join(sorted(places))} may)")
    return sorted(found)


@pytest.fixture(scope="module")
def package_imports() -> list[Import]:
    return imports(SOURCE, PACKAGE)


def test_the_package_has_no_import_circle(package_imports):
    found = cycles(package_imports)
    assert not found, "import circles:\n" + "\n".join(" -> ".join(path) for path in found)


def test_no_import_runs_against_the_flow(package_imports):
    found = against_the_flow(package_imports, LAYERS)
    assert not found, "imports against the flow (see LAYERS):\n" + "\n".join(found)


def test_torch_and_open3d_are_imported_only_where_they_belong(package_imports):
    found = third_party_outside(package_imports, THIRD_PARTY)
    assert not found, "\n".join(found)


def test_every_layer_names_only_layers_of_the_table():
    names = set(LAYERS) | {"*"}
    assert all(allowed <= names for _, allowed in LAYERS.values())
    members = [m for ms, _ in LAYERS.values() for m in ms]
    assert len(members) == len(set(members)), "a module in two layers"


def _package(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / "pkg" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "pkg"


def test_the_checks_find_a_circle_a_backward_import_and_a_misplaced_torch(tmp_path):
    """A small package with one of each fault, so the checks above are known to catch them."""
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "low/__init__.py": "",
            "low/a.py": "def f():\n    from pkg.low.b import g  # deferred, still an import\n",
            "low/b.py": "from .a import f\nimport torch\n",
            "high/__init__.py": "from pkg.low import a\n",
            "high/c.py": "from pkg.high import d\n",
            "high/d.py": "import pkg.high.c\n",
            "low/e.py": "from pkg.high.c import something\n",
        },
    )
    edges = imports(root, "pkg")
    assert sorted(cycles(edges)) == [["high.c", "high.d", "high.c"], ["low.a", "low.b", "low.a"]]
    layers = {BASE: ({""}, set()), "low": ({"low"}, {BASE}), "high": ({"high"}, {BASE, "low"})}
    assert against_the_flow(edges, layers) == ["low.e:1 imports high.c (low may not import high)"]
    assert third_party_outside(edges, {"torch": {"high"}}) == ["low.b:2 imports torch (only high may)"]
    assert against_the_flow(edges, {"low": ({"low"}, set())}) == [
        "high.c: in no layer of LAYERS", "high.d: in no layer of LAYERS", "high: in no layer of LAYERS"
    ]
