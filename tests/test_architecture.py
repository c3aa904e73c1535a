"""The import graph of ``src/schelling`` runs one way: core < models < sweep < studies < figures.

Every import is read with :mod:`ast` (module level and inside functions, relative imports
resolved, ``importlib.import_module("...")`` with a literal name included) and checked for

- an import from a lower layer into a higher one,
- a cycle between packages (a package: a top-level module or folder under ``schelling``),
- a module of a model folder importing that folder's facade (``model.py``), directly or through
  the folder's ``__init__``: only the facade imports the engines, never the reverse.

``schelling/__init__.py`` (the public API, which re-exports lazily from every layer) is the one
module exempt. The checker is tested on planted trees, so that it is seen to fail.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
ROOT = "schelling"

MODELS = ("rules", "wellmixed", "lattice", "ring", "patches")
ORCHESTRATION = ("sweep",)
STUDIES = ("studies",)
PRESENTATION = ("figures", "report", "cli", "explore", "__main__")
LAYER_NAMES = ("core", "models", "orchestration", "studies", "presentation")
#: Model folders whose engines must not import the facade.
FACADE = "model"
#: The public API: it may re-export from every layer.
EXEMPT = (ROOT,)


@dataclass(frozen=True)
class Edge:
    """One import: ``source`` imports ``target`` at ``line`` (module names, dotted);
    ``resolved``: the module named exists (a broken import names a module that does not)."""

    source: str
    target: str
    line: int
    resolved: bool = True

    def __str__(self) -> str:
        return f"{self.source} -> {self.target} (line {self.line})"


def package_of(module: str) -> str:
    """The package a module belongs to: ``schelling.X`` for ``schelling.X[.Y...]``."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def layer_of(module: str) -> int:
    """0 core, 1 models, 2 orchestration, 3 studies, 4 presentation."""
    name = package_of(module).split(".")[-1]
    for rank, names in enumerate((MODELS, ORCHESTRATION, STUDIES, PRESENTATION), start=1):
        if name in names:
            return rank
    return 0


def discover(src: Path, root: str = ROOT) -> dict[str, Path]:
    """Module name -> file, for every ``.py`` file of the package ``root`` under ``src``."""
    modules = {}
    for path in sorted((src / root).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _base(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute module named by a (possibly relative) ``from ... import``."""
    if level == 0:
        return name or ""
    parts = module.split(".")
    if not is_package:
        parts = parts[:-1]
    if level > 1:
        parts = parts[: len(parts) - (level - 1)]
    return ".".join([*parts, name] if name else parts)


def _literal_import(node: ast.Call) -> tuple[str, int] | None:
    """``importlib.import_module("x")`` / ``import_module(".x", package)``: the name and level."""
    func = node.func
    called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if called != "import_module" or not node.args:
        return None
    arg = node.args[0]
    if not (isinstance(arg, ast.Constant) and isinstance(arg.value, str)):
        return None
    name = arg.value
    level = len(name) - len(name.lstrip("."))
    return name[level:], level


def imports_of(module: str, path: Path, known: set[str], root: str = ROOT) -> list[Edge]:
    """Every import of a package-internal module made anywhere in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    targets: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, is_package, node.level, node.module)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                targets.append((sub if sub in known else base, node.lineno))
        elif isinstance(node, ast.Call) and (found := _literal_import(node)):
            name, level = found
            targets.append((_base(module, is_package, level, name) if level else name,
                            node.lineno))
    edges = []
    for target, line in targets:
        if target != root and not target.startswith(root + "."):
            continue
        resolved = target in known
        while target not in known and "." in target:  # an attribute of a module
            target = target.rsplit(".", 1)[0]
        if target != module or not resolved:
            edges.append(Edge(module, target, line, resolved))
    return edges


def import_graph(src: Path = SRC, root: str = ROOT) -> list[Edge]:
    """All package-internal imports of ``root`` under ``src``."""
    modules = discover(src, root)
    known = set(modules)
    return [edge for name, path in modules.items() for edge in imports_of(name, path, known, root)]


def upward(edges: list[Edge]) -> list[Edge]:
    """Imports from a lower layer into a higher one."""
    return [e for e in edges if e.source not in EXEMPT and layer_of(e.target) > layer_of(e.source)]


def package_cycles(edges: list[Edge]) -> list[list[str]]:
    """The strongly connected sets of two or more packages (Tarjan), sorted."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        a, b = package_of(e.source), package_of(e.target)
        if e.source in EXEMPT or a == b or a == ROOT or b == ROOT:
            continue
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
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
    return sorted(found)


def facade_imports(edges: list[Edge], root: str = ROOT) -> list[Edge]:
    """A model folder's modules (other than its facade and ``__init__``) importing its facade."""
    bad = []
    for e in edges:
        pkg = package_of(e.source)
        if pkg.split(".")[-1] not in MODELS or e.source in (pkg, f"{pkg}.{FACADE}"):
            continue
        if e.target in (f"{pkg}.{FACADE}", pkg):
            bad.append(e)
    return bad


def violations(src: Path = SRC, root: str = ROOT) -> list[str]:
    """Every breach of the layering, one line each."""
    edges = import_graph(src, root)
    out = [f"upward: {e} [{LAYER_NAMES[layer_of(e.source)]} -> {LAYER_NAMES[layer_of(e.target)]}]"
           for e in upward(edges)]
    out += [f"cycle: {' <-> '.join(c)}" for c in package_cycles(edges)]
    out += [f"facade: {e}" for e in facade_imports(edges, root)]
    out += [f"unresolved: {e}" for e in edges if not e.resolved]
    return out


# ---- the package ------------------------------------------------------------------------------


def test_the_graph_is_read():
    """The checker sees the imports it must judge (an empty graph would pass everything)."""
    edges = import_graph()
    pairs = {(e.source, e.target) for e in edges}
    assert ("schelling.sweep.tasks", "schelling.errors") in pairs
    assert ("schelling.wellmixed.model", "schelling.wellmixed.stochastic") in pairs
    assert len(edges) > 200


def test_imports_run_downward_only():
    assert [v for v in violations() if v.startswith("upward")] == []


def test_no_cycle_between_packages():
    assert [v for v in violations() if v.startswith("cycle")] == []


def test_every_import_names_a_module_that_exists():
    assert [v for v in violations() if v.startswith("unresolved")] == []


def test_engines_do_not_import_their_facade():
    assert [v for v in violations() if v.startswith("facade")] == []


# ---- the checker, on planted trees ------------------------------------------------------------


def _plant(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = tmp_path / "schelling" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    for folder in [p for p in (tmp_path / "schelling").rglob("*") if p.is_dir()] + [
            tmp_path / "schelling"]:
        (folder / "__init__.py").touch()
    return tmp_path


_CLEAN = {
    "errors.py": "",
    "wellmixed/model.py": "from . import stochastic\nfrom ..errors import x\n",
    "wellmixed/stochastic.py": "from ..errors import x\n",
    "sweep/runners.py": "from ..wellmixed import model\n",
    "studies/unjamming.py": "from ..sweep import runners\n",
    "cli/main.py": "import schelling.studies.unjamming\n",
}


def test_a_clean_tree_passes(tmp_path):
    assert violations(_plant(tmp_path, _CLEAN)) == []


@pytest.mark.parametrize("where, text, expect", [
    # a model reaching up into the sweep runner, inside a function
    ("wellmixed/jamming.py", "def f():\n    from ..sweep import runners\n",
     "upward: schelling.wellmixed.jamming -> schelling.sweep.runners"),
    # core reaching up to presentation through importlib
    ("results.py", "import importlib\nimportlib.import_module('schelling.cli.main')\n",
     "upward: schelling.results -> schelling.cli.main"),
    # an engine importing its facade
    ("wellmixed/stochastic.py", "from .model import WellMixed\n",
     "facade: schelling.wellmixed.stochastic -> schelling.wellmixed.model"),
    # a relative import one level short (a moved module): it names no module
    ("report/build.py", "def f():\n    from .figures import fig1\n",
     "unresolved: schelling.report.build -> schelling.report"),
    # ... or the folder's __init__ (which re-exports the facade)
    ("wellmixed/stochastic.py", "from . import WellMixed\n",
     "facade: schelling.wellmixed.stochastic -> schelling.wellmixed (line 1)"),
])
def test_the_checker_flags_a_planted_breach(tmp_path, where, text, expect):
    found = violations(_plant(tmp_path, {**_CLEAN, where: text}))
    assert any(v.startswith(expect) for v in found), found


def test_the_checker_flags_a_planted_cycle(tmp_path):
    # two core modules importing each other: no layer is crossed, but the packages cycle
    files = {**_CLEAN, "seeds.py": "from .results import x\n",
             "results.py": "from . import seeds\n"}
    assert violations(_plant(tmp_path, files)) == ["cycle: schelling.results <-> schelling.seeds"]


def test_the_public_api_alone_is_exempt(tmp_path):
    lazy = "import importlib\nimportlib.import_module('.cli.main', __name__)\n"
    assert violations(_plant(tmp_path, {**_CLEAN, "__init__.py": lazy})) == []
    lazy = lazy.replace("'.cli", "'..cli")
    found = violations(_plant(tmp_path, {**_CLEAN, "wellmixed/__init__.py": lazy}))
    assert found == ["upward: schelling.wellmixed -> schelling.cli.main (line 2) "
                     "[models -> presentation]",
                     "cycle: schelling.cli <-> schelling.studies <-> schelling.sweep "
                     "<-> schelling.wellmixed"]


if __name__ == "__main__":  # print today's breaches
    print("\n".join(violations()))
