"""The direction of imports (docs/architecture.md): every module of planner/, drivers/ and sim/
sits in one layer, imports only from its own layer or below, takes part in no circle, and
imports another package's private modules (``_name``) never.

The imports are read from the source (``ast``), at module level and inside functions, type-
checking blocks included, so a lazy import cannot hide an upward one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("planner", "drivers", "sim")

#: Bottom to top. A module belongs to the first layer with a prefix naming it or a package above it.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "foundations",
        (
            "planner.types",
            "planner.version",
            "planner.errors",
            "planner.ties",
            "planner.progress",
            "planner.kernels",
            "planner.validate",
            "planner.pose",
            "planner.geometry",
            "planner.clamps",
            "planner.outputs",
            "planner.plots",
            "planner.polyline",
            "planner.banded",
            "planner.crossings",
            "planner.verdicts",
        ),
    ),
    ("configuration", ("planner.servos", "planner.calibration", "planner.config", "planner.configs")),
    ("curves and solvers", ("planner.curves", "planner.gnb", "planner.cbs", "planner.rod", "planner.rod3d")),
    ("motion", ("planner.motion",)),
    ("the simulated cell", ("sim",)),
    ("drivers", ("drivers",)),
    ("jobs", ("planner.jobs",)),
    ("orchestration", ("planner.run", "planner.batch")),
    ("command line", ("planner.cli",)),
    # the package itself: only its version and the lazy name ``planner.fairness`` (the README's tour)
    ("the planner package", ("planner",)),
)


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    """Every module of the three packages, by dotted name (a package by its ``__init__``)."""
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The tree's module that importing ``name`` loads (the longest known prefix), if any."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def imports(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The tree's modules that ``module`` imports anywhere in its source."""
    out: set[str] = set()
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # ``from X import y``: the module X.y when there is one, else X (whose name y is)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for target in targets:
            resolved = _resolve(target, known)
            if resolved is not None and resolved != module:
                out.add(resolved)
    return out


def layer_of(module: str) -> int:
    if module == "planner":
        return len(LAYERS) - 1
    for index, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return index
    raise AssertionError(f"{module} is in no layer: place it in LAYERS (and in docs/architecture.md)")


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    known = modules()
    return {m: imports(m, p, known) for m, p in known.items()}


def test_the_graph_is_read(graph: dict[str, set[str]]) -> None:
    """A reader that found nothing would pass every rule: the known arrows must be there."""
    assert "planner.gnb._solve" in graph["planner.gnb"]
    assert "planner.jobs.wire._evaluate" in graph["planner.jobs.wire._job"]
    assert "planner.jobs" in graph["planner.run"] and "drivers.dynamixel" in graph["planner.run"]
    assert "sim.cell" in graph["drivers.mujoco"]
    assert len(graph) > 80


def test_every_module_has_a_layer(graph: dict[str, set[str]]) -> None:
    for module in graph:
        layer_of(module)


def test_no_module_imports_up(graph: dict[str, set[str]]) -> None:
    upward = [
        f"{m} ({LAYERS[layer_of(m)][0]}) imports {t} ({LAYERS[layer_of(t)][0]})"
        for m, targets in sorted(graph.items())
        for t in sorted(targets)
        if layer_of(t) > layer_of(m)
    ]
    assert upward == []


def test_no_circles(graph: dict[str, set[str]]) -> None:
    """Depth-first search for a back edge; the circle found is named."""
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                return path[path.index(t) :] + [t]
            if t not in state and (found := visit(t)):
                return found
        state[m] = 2
        path.pop()
        return None

    for m in sorted(graph):
        if m not in state:
            circle = visit(m)
            assert circle is None, " -> ".join(circle)


def test_private_modules_stay_in_their_package(graph: dict[str, set[str]]) -> None:
    def private_package(module: str) -> str | None:
        parent, _, leaf = module.rpartition(".")
        return parent if leaf.startswith("_") else None

    leaks = [
        f"{m} imports {t}"
        for m, targets in sorted(graph.items())
        for t in sorted(targets)
        if (pkg := private_package(t)) is not None and not (m == pkg or m.startswith(pkg + "."))
    ]
    assert leaks == []


def test_an_upward_import_is_caught(tmp_path: Path) -> None:
    """The rules see a lazy, function-level import of a higher layer (a planted example)."""
    source = tmp_path / "geometry.py"
    source.write_text("def f():\n    from planner.jobs import wire\n    return wire\n", encoding="utf-8")
    found = imports("planner.geometry", source, modules())
    assert "planner.jobs.wire" in found and layer_of("planner.jobs.wire") > layer_of("planner.geometry")
