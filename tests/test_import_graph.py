"""The import graph of pmmkit runs one way, in pipeline order, with no cycle.

Read from the source (every ``import`` and ``from ... import``, at module level and inside
functions), not by importing: a deferred import that points up the pipeline or closes a loop
is as much a design fault as one at the top of a file. The order of the stages is the one
docs/architecture.md draws; a module or package that is not in it fails here until it is given
a place (and a line in the document).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pmmkit"

#: Stages from the bottom up: a module may import its own stage and those below, never above.
STAGES = (
    # vocabulary and physics, flat modules
    ("errors", "constants", "units", "limits", "kinds", "conventions", "ship", "record", "waves",
     "shallow_water", "water", "tank", "datasets", "outputs", "_json", "_format", "_validate",
     "_provenance", "_progress", "_lazy", "_processes", "_malloc"),
    ("fitting",),
    ("io",),
    ("seakeeping",),
    ("captive",),
    ("campaign",),
    ("derivatives",),
    ("models",),
    ("model_building",),
    ("simulation",),
    ("trials",),
    ("uncertainty",),
    ("virtual",),
    ("reporting",),
    ("cases",),
    ("study",),
    ("cli", "__main__"),
)
RANK = {name: i for i, names in enumerate(STAGES) for name in names}
# the package's face (pmmkit/__init__.py) and the finder of the 0.1 paths sit outside the order
OUTSIDE = {"__init__", "_compat"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _targets(module: str, node, is_package: bool) -> list[str]:
    """The pmmkit modules an import statement loads (a submodule named in ``from X import y``
    is the submodule, not X)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in MODULES]
    if node.level:
        base = module.split(".")[: None if is_package else -1]
        base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    out, plain = [], False
    for alias in node.names:
        sub = f"{source}.{alias.name}"
        if sub in MODULES:
            out.append(sub)
        else:
            plain = True
    if plain and source in MODULES:
        out.append(source)
    return out


def _edges() -> list[tuple[str, str, int, bool]]:
    """(importer, imported, line, inside a function) for every pmmkit import."""
    edges = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        deferred = {id(n) for f in ast.walk(tree)
                    if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                    for n in ast.walk(f) if isinstance(n, (ast.Import, ast.ImportFrom))}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _targets(module, node, path.name == "__init__.py"):
                    # importing a module runs its packages' faces: not an edge of its own
                    if target != module and not module.startswith(target + "."):
                        edges.append((module, target, node.lineno, id(node) in deferred))
    return edges


EDGES = _edges()


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_the_graph_is_read():
    # the reader itself: it sees module-level and deferred imports, relative or absolute
    assert len(MODULES) > 100 and len(EDGES) > 300
    assert any(deferred for *_, deferred in EDGES)
    assert any(a == "pmmkit.study" and b == "pmmkit.model_building" for a, b, *_ in EDGES)
    assert any(a == "pmmkit.derivatives.table" and b == "pmmkit.derivatives.files"
               for a, b, *_ in EDGES)  # "from pmmkit.derivatives import files": the submodule


def test_every_module_has_a_stage():
    missing = sorted({_stage(m) for m in MODULES} - set(RANK) - OUTSIDE)
    assert not missing, (f"modules outside the stages of docs/architecture.md: {missing}; "
                         "give each a stage here and in the document")


def test_no_import_points_up_the_pipeline():
    up = [f"{a} -> {b} (line {line}{', in a function' if deferred else ''})"
          for a, b, line, deferred in EDGES
          if _stage(a) not in OUTSIDE and _stage(b) not in OUTSIDE
          and RANK[_stage(b)] > RANK[_stage(a)]]
    assert not up, "imports from a lower stage of a higher one:\n" + "\n".join(up)


def _cycles(edges) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {}
    for a, b, *_ in edges:
        graph.setdefault(a, set()).add(b)
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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

    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    assert _cycles(EDGES) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles([("a", "b", 1, False), ("b", "c", 1, True), ("c", "a", 1, False),
                    ("c", "d", 1, False)]) == [["a", "b", "c"]]


PLACES = sorted(f"{n}.py" if (PACKAGE / f"{n}.py").exists() else f"{n}/"
                for names in STAGES for n in names
                if (PACKAGE / f"{n}.py").exists() or (PACKAGE / n).is_dir())


@pytest.mark.parametrize("place", PLACES)
def test_each_stage_is_in_the_architecture_document(place):
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert place in doc, f"docs/architecture.md does not place {place}"
