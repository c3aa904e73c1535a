"""No function outside a numba kernel runs past 85 lines (signature and docstring included)."""
from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import schelling

MAX_LINES = 85
SOURCE = Path(schelling.__file__).parent
NUMBA_DECORATORS = {"njit", "jit"}


def _decorator_name(node: ast.expr) -> str:
    """``njit`` for ``@njit``, ``@njit(cache=True)``, ``@numba.njit`` or ``@nb.njit(...)``."""
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Attribute):
        return node.attr
    if isinstance(node, ast.Name):
        return node.id
    return ""


def long_functions(source: str, max_lines: int = MAX_LINES) -> list[tuple[str, int]]:
    """(name, lines) of every function longer than ``max_lines`` that is not a numba kernel."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        if any(_decorator_name(d) in NUMBA_DECORATORS for d in node.decorator_list):
            continue
        lines = node.end_lineno - node.lineno + 1
        if lines > max_lines:
            out.append((node.name, lines))
    return out


def test_the_check_fails_on_a_planted_long_function():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    planted = f"def too_long():\n{body}\n    return x0\n"
    assert long_functions(planted) == [("too_long", MAX_LINES + 2)]
    # a kernel of the same length passes, in each spelling of the decorator
    for decorator in ("@njit(cache=True)", "@numba.njit", "@nb.jit(nopython=True)"):
        assert long_functions(f"{decorator}\n{planted}") == []
    # a method is checked too; a function exactly at the limit passes
    method = "class C:\n" + textwrap.indent(planted, "    ")
    assert long_functions(method) == [("too_long", MAX_LINES + 2)]
    assert long_functions(planted, max_lines=MAX_LINES + 2) == []


def test_no_function_outside_a_numba_kernel_is_longer_than_85_lines():
    modules = sorted(SOURCE.rglob("*.py"))
    assert len(modules) > 20  # the package's own modules, not an empty folder
    offenders = [f"{path.relative_to(SOURCE)}: {name} ({lines} lines)"
                 for path in modules
                 for name, lines in long_functions(path.read_text(encoding="utf-8"))]
    assert offenders == []
