"""The package layout: no import cycles, and imports only in the allowed directions.

The import graph is read from the source (every ``import`` statement, at
module level or inside functions, so lazy imports count too) without
importing anything.  Layers of :mod:`ctilc_runtime`, lowest first:
``output`` < ``sim`` < ``experiment`` < ``report`` < ``cli``; a module may
import its own layer and the layers below.  Sub-packages of
:mod:`ilc_analysis`, lowest first (:data:`ANALYSIS_RANKS`): the foundation
(``exceptions``, ``arguments``, ``limits``, ``paper``, ``compute``) <
``systems`` < ``norms`` = ``dob`` < ``ilc`` < ``verdicts`` = ``prediction`` <
``config`` < ``analysis`` < ``design`` = ``responses``; a module may import its own
sub-package and those of a strictly lower rank (so ``norms`` and ``dob``
never import each other, nor ``verdicts`` and ``prediction``).
:mod:`ilc_analysis` imports neither :mod:`ctilc_runtime` nor :mod:`proofs`;
:mod:`proofs` imports only :mod:`ilc_analysis`; matplotlib is imported only
under ``report``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ilc_analysis", "ctilc_runtime", "proofs")
LAYERS = ("output", "sim", "experiment", "report", "cli")

#: Rank of each part of :mod:`ilc_analysis` (the first name under the package); a module may import
#: its own part and parts of a strictly lower rank (the foundation, rank 0, may also import itself).  The
#: package's ``__init__`` may import every part.
ANALYSIS_RANKS = {
    "exceptions": 0, "arguments": 0, "limits": 0, "paper": 0, "compute": 0, "results": 0,
    "systems": 1, "norms": 2, "dob": 2, "ilc": 3, "verdicts": 4, "prediction": 4, "config": 5, "analysis": 6,
    "design": 7, "responses": 7,
}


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


def _part(module: str) -> str | None:
    """The sub-package (or top-level module) of :mod:`ilc_analysis` that ``module`` belongs to."""
    parts = module.split(".")
    return parts[1] if parts[0] == "ilc_analysis" and len(parts) > 1 else None


def forbidden_analysis_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Edges of ``graph`` that break the ranks of :data:`ANALYSIS_RANKS` (unknown parts are forbidden)."""
    bad = []
    for module, targets in graph.items():
        mine = _part(module)
        if mine is None:
            continue
        for t in sorted(targets):
            theirs = _part(t)
            if theirs is None or theirs == mine:
                continue
            if mine not in ANALYSIS_RANKS or theirs not in ANALYSIS_RANKS:
                bad.append((module, t))
                continue
            r_mine, r_theirs = ANALYSIS_RANKS[mine], ANALYSIS_RANKS[theirs]
            if r_theirs > r_mine or (r_theirs == r_mine and r_mine > 0):   # the foundation may import itself
                bad.append((module, t))
    return bad


def test_every_analysis_module_has_a_rank():
    parts = {_part(m) for m in MODULES if _part(m) is not None}
    assert parts == set(ANALYSIS_RANKS), parts ^ set(ANALYSIS_RANKS)


def test_analysis_imports_point_down():
    assert forbidden_analysis_imports(GRAPH) == []


@pytest.mark.parametrize("edge", [
    ("ilc_analysis.systems.lti", "ilc_analysis.ilc.laws"),          # upward: systems is below ilc
    ("ilc_analysis.norms.certified", "ilc_analysis.dob.observer"),  # sideways: norms and dob share a rank
    ("ilc_analysis.ilc.coupled", "ilc_analysis.analysis"),          # upward to the top module
    ("ilc_analysis.arguments", "ilc_analysis.systems.lti"),         # the foundation imports no theory
])
def test_layout_check_rejects_a_forbidden_import(edge):
    """The rank check can fail: one forbidden edge added to the real graph is reported, and only it."""
    module, target = edge
    graph = {m: set(t) for m, t in GRAPH.items()}
    graph[module].add(target)
    assert forbidden_analysis_imports(graph) == [edge]


def test_every_analysis_subpackage_documents_itself_and_declares_its_api():
    import importlib

    for part in sorted(p for p in ANALYSIS_RANKS if _is_package(f"ilc_analysis.{p}")):
        mod = importlib.import_module(f"ilc_analysis.{part}")
        doc = ast.get_docstring(ast.parse(MODULES[f"ilc_analysis.{part}"].read_text(encoding="utf-8")))
        assert doc and len(doc.split()) >= 20, part
        assert mod.__all__ and all(getattr(mod, n) is not None for n in mod.__all__), part


def test_top_level_keeps_a_handful_of_modules():
    top = sorted(m for m in MODULES if m.count(".") == 1 and m.startswith("ilc_analysis.") and not _is_package(m))
    # analysis, responses (its curves); arguments, exceptions, limits, paper, results (the foundation)
    assert len(top) <= 7, top


def test_no_two_modules_share_a_name():
    """Module names are unique across the project (and never a sub-package's name), except the CLI,
    whose ``cli/<subcommand>.py`` modules are named after their subcommands."""
    seen: dict[str, str] = {}
    clashes = []
    for m in sorted(MODULES):
        if m.startswith("ctilc_runtime.cli") or m in PACKAGES:
            continue
        name = m.rpartition(".")[2]
        if name in seen:
            clashes.append((seen[name], m))
        seen[name] = m
    assert clashes == [], clashes
