"""The package layout: no import cycles, and imports only in the allowed directions.

The import graph is read from the source (every ``import`` statement, at
module level or inside functions, so lazy imports count too) without
importing anything.  Layers of :mod:`ctilc_runtime`, lowest first:
``output`` < ``sim`` < ``experiment`` < ``report`` < ``cli``; a module may
import its own layer and the layers below.  :mod:`ilc_analysis` imports
neither :mod:`ctilc_runtime` nor :mod:`proofs`; :mod:`proofs` imports only
:mod:`ilc_analysis`; matplotlib is imported only under ``report``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ilc_analysis", "ctilc_runtime", "proofs")
LAYERS = ("output", "sim", "experiment", "report", "cli")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(name: str) -> str | None:
    """The longest known module that ``name`` starts with (``a.b.func`` -> ``a.b``)."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        cand = ".".join(parts[:i])
        if cand in MODULES:
            return cand
    return None


def imports_of(module: str) -> set[str]:
    """Project modules imported by ``module`` (edges of the import graph)."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    package = module if _is_package(module) else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            # ``from pkg import sub`` imports the module pkg.sub; ``from pkg import name`` the module pkg
            names = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in MODULES else stem for a in node.names]
        else:
            continue
        for n in names:
            target = _resolve(n)
            if target is not None and target != module:
                found.add(target)
    return found


GRAPH = {m: imports_of(m) for m in MODULES}


def _external_imports(module: str) -> set[str]:
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm: the components with more than one module (the cycles)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_cycle_detector_finds_a_cycle():
    """The detector itself can fail: a three-module ring is reported, a chain is not."""
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_graph_sees_lazy_imports():
    """Imports inside functions are edges too (the CLI imports its layers lazily)."""
    assert "ctilc_runtime.experiment.run" in GRAPH["ctilc_runtime.cli.run"]
    assert "ctilc_runtime.report.build" in GRAPH["ctilc_runtime.cli.reproduce"]


def test_no_import_cycles():
    assert strongly_connected(GRAPH) == []


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] == "ctilc_runtime" and len(parts) > 1:
        return LAYERS.index(parts[1])
    return None


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _layer(m) is not None))
def test_runtime_imports_point_down(module):
    """A runtime module imports only its own layer and the layers below it."""
    mine = _layer(module)
    wrong = sorted(t for t in GRAPH[module]
                   if t.startswith("ctilc_runtime") and (_layer(t) is None or _layer(t) > mine))
    assert wrong == [], f"{module} ({LAYERS[mine]}) imports higher layers: {wrong}"


def test_analysis_and_proofs_stay_below_the_runtime():
    for module, targets in GRAPH.items():
        if module.startswith("ilc_analysis"):
            assert all(t.startswith("ilc_analysis") for t in targets), (module, targets)
        if module.startswith("proofs"):
            assert all(t.startswith(("ilc_analysis", "proofs")) for t in targets), (module, targets)


def test_computation_never_imports_plotting():
    plotting = sorted(m for m in MODULES if "matplotlib" in _external_imports(m))
    assert plotting and all(m.startswith("ctilc_runtime.report") for m in plotting), plotting


def test_every_subpackage_documents_what_it_owns_and_may_import():
    for layer in LAYERS:
        doc = ast.get_docstring(ast.parse(MODULES[f"ctilc_runtime.{layer}"].read_text(encoding="utf-8")))
        assert doc and ("import" in doc), layer


def test_public_api_resolves():
    import ctilc_runtime
    import ilc_analysis

    for pkg in (ilc_analysis, ctilc_runtime):
        assert pkg.__all__, pkg.__name__
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, (pkg.__name__, name)
    assert {"design_q", "sampled_loop", "sampled_loop_ss", "plant_zoh", "pd_discrete"} <= set(ilc_analysis.__all__)
