"""The layers rule: the patches model imports only core modules and itself."""

import ast
from pathlib import Path

import schelling.patches

CORE = {"params", "seeds", "results", "validation", "errors", "progress", "_lazy"}
OUTSIDE = {"numpy", "scipy", "xarray", "numba", "networkx", "libpysal", "matplotlib",
           "__future__", "math",
           "os", "re", "json", "collections", "dataclasses", "functools", "pathlib", "typing",
           "importlib", "warnings"}


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):  # module level and inside functions
        if isinstance(node, ast.ImportFrom):
            yield node.level, node.module or ""
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield 0, alias.name


def _allowed(level: int, module: str) -> bool:
    top = module.split(".")[0]
    return level == 1 or (level == 2 and top in CORE) or (level == 0 and top in OUTSIDE)


def test_patches_imports_only_core_modules_and_itself():
    folder = Path(schelling.patches.__file__).parent
    bad = [f"{path.name}: {'.' * level}{module}" for path in sorted(folder.glob("*.py"))
           for level, module in _imports(path) if not _allowed(level, module)]
    assert not bad, bad


def test_the_check_would_catch_a_sibling_or_a_presentation_import(tmp_path):
    wrong = tmp_path / "wrong.py"
    wrong.write_text("from ..errors import SchellingError\n"
                     "def f():\n    from ..ring import Ring\n    from ..cli import main\n"
                     "import schelling.sweep\n")
    assert {m for lvl, m in _imports(wrong) if not _allowed(lvl, m)} == \
        {"ring", "cli", "schelling.sweep"}
