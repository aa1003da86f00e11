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

FOUNDATIONS = frozenset({"", "errors", "atomic", "checks", "jsonfile", "devices", "memory", "choices"})


@dataclass(frozen=True)
class Layer:
    packages: frozenset[str]  # top-level modules or packages of frinet_cli ("" is frinet_cli/__init__.py)
    below: tuple[int, ...]  # the layers (indices into LAYERS) it may import
    also: frozenset[str] = frozenset()  # the packages of its own layer it may import (each may import itself)


# The table of docs/architecture.md ("Packages, one job each"), layer by layer, the foundations first.
LAYERS = [
    Layer(FOUNDATIONS, (), also=FOUNDATIONS),  # 0: errors, atomic writes, checks, JSON, devices, enums
    Layer(frozenset({"core"}), (0,)),  # 1: the plan's types and geometry, in metres
    Layer(frozenset({"pointcloud", "fitting", "writers"}), (0, 1)),  # 2: scan -> evidence; fitting; output files
    Layer(frozenset({"data", "synth"}), (0, 1, 2), also=frozenset({"data"})),  # 3: datasets; synth also data
    Layer(frozenset({"model", "checkpoints"}), (0, 1), also=frozenset({"model"})),  # 4: the network, on disk
    Layer(frozenset({"training", "inference"}), (0, 1, 2, 3, 4)),  # 5: neither imports the other
    Layer(frozenset({"evaluation"}), (0, 1, 2, 3, 4, 5)),  # 6
    Layer(frozenset({"commands", "cli"}), (0, 1, 2, 3, 4, 5, 6), also=frozenset({"commands"})),  # 7: the CLI
]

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


def may_import(layers: list[Layer], source: str, target: str) -> bool | None:
    """Whether module ``source`` may import module ``target`` (None: one of them is in no layer)."""
    top, other = source.partition(".")[0], target.partition(".")[0]
    where = {package: index for index, layer in enumerate(layers) for package in layer.packages}
    if top not in where or other not in where:
        return None
    layer = layers[where[top]]
    return top == other or where[other] in layer.below or other in layer.also


def against_the_flow(edges: list[Import], layers: list[Layer]) -> list[str]:
    """One line per import from a layer into one it may not import, or from a module in no layer."""
    found = []
    where = {package for layer in layers for package in layer.packages}
    for edge in edges:
        if not edge.internal:
            continue
        allowed = may_import(layers, edge.source, edge.target)
        if allowed is None:
            missing = next(m for m in (edge.source, edge.target) if m.partition(".")[0] not in where)
            found.append(f"{missing.partition('.')[0] or PACKAGE}: in no layer of LAYERS")
        elif not allowed:
            a, b = (next(i for i, layer in enumerate(layers) if m.partition(".")[0] in layer.packages)
                    for m in (edge.source, edge.target))  # fmt: skip
            found.append(f"{edge.source}:{edge.line} imports {edge.target} (layer {a} may not import layer {b})")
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
    assert not found, "imports against the flow (LAYERS, as docs/architecture.md draws them):\n" + "\n".join(found)


def test_torch_and_open3d_are_imported_only_where_they_belong(package_imports):
    found = third_party_outside(package_imports, THIRD_PARTY)
    assert not found, "\n".join(found)


def test_the_table_runs_one_way():
    """Each layer imports only layers below it (lower index), and each package is in one layer."""
    assert all(all(b < index for b in layer.below) for index, layer in enumerate(LAYERS))
    assert all(layer.also <= layer.packages for layer in LAYERS)
    packages = [p for layer in LAYERS for p in layer.packages]
    assert len(packages) == len(set(packages)), "a package in two layers"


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
    layers = [Layer(frozenset({""}), ()), Layer(frozenset({"low"}), (0,)), Layer(frozenset({"high"}), (0, 1))]
    assert against_the_flow(edges, layers) == ["low.e:1 imports high.c (layer 1 may not import layer 2)"]
    assert third_party_outside(edges, {"torch": {"high"}}) == ["low.b:2 imports torch (only high may)"]
    assert against_the_flow(edges, [Layer(frozenset({"low"}), ())]) == ["high: in no layer of LAYERS"]
