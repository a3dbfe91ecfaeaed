"""The codebase's own rules (issue 24): short functions, long modules say why, nothing imports the CLI's words."""

from __future__ import annotations

import ast
from pathlib import Path

import robocodraw

SOURCE = Path(robocodraw.__file__).parent
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 450
#: Functions allowed to be longer: the FastAPI route factory (its routes are closures over the booth).
LONG_FUNCTIONS_ALLOWED = {("booth/app.py", "create_app")}


def _modules():
    for path in sorted(SOURCE.rglob("*.py")):
        yield path.relative_to(SOURCE).as_posix(), path.read_text()


def _jitted(node: ast.FunctionDef) -> bool:
    """A numba kernel (``@njit`` / ``@njit(...)``): loops written out for the compiler."""
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        if isinstance(target, ast.Name) and target.id in ("njit", "jit"):
            return True
    return False


def test_no_function_is_over_80_lines_outside_the_kernels():
    long = []
    for relative, text in _modules():
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _jitted(node):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES and (relative, node.name) not in LONG_FUNCTIONS_ALLOWED:
                    long.append(f"{relative}:{node.lineno} {node.name} ({length} lines)")
    assert long == []


def test_a_module_over_450_lines_says_why_on_its_first_line():
    unexplained = [f"{relative} ({len(text.splitlines())} lines)" for relative, text in _modules()
                   if len(text.splitlines()) > MAX_MODULE_LINES and not text.startswith("# Over 450 lines: ")]
    assert unexplained == []
