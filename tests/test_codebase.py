"""The codebase's own rules (issues 24 and 31): short functions, long modules listed with their reason, no import circles."""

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


#: The modules allowed over 450 lines, each with the reason a reviewer accepted; a module must say
#: the same on its first line (``# Over 450 lines: <reason>``).
LONG_MODULES = {
    "planning/_kernels.py": "numba kernels that call each other stay in one module",
    "evaluation/reproduction/experiments.py": "the paper's three experiments",
    "robot/job.py": "the job file, its checks and execute_job",
    "booth/booth.py": "the queue, its workers and the operator's controls share one lock",
    "style/train.py": "the configuration, losses, trainer and checkpoints of one training loop",
}


def test_a_module_over_450_lines_is_listed_with_its_reason():
    long = {relative: text for relative, text in _modules() if len(text.splitlines()) > MAX_MODULE_LINES}
    assert sorted(set(long) - set(LONG_MODULES)) == [], "a new long module: split it, or list it here with its reason"
    assert sorted(set(LONG_MODULES) - set(long)) == [], "no longer long: take it off the list"
    for relative, reason in LONG_MODULES.items():
        first = long[relative].splitlines()[0]
        assert first.startswith("# Over 450 lines: ") and reason in first, f"{relative} must say why on its first line"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SOURCE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_graph() -> tuple[dict[str, set[str]], list[str]]:
    """Module -> the package modules it imports (at the top, in functions, anywhere), and the
    ``if TYPE_CHECKING:`` blocks that give no reason in a comment on their line."""
    paths = {_module_name(p): p for p in SOURCE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in paths}
    unexplained = []
    for name, path in paths.items():
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        typing_only = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and _is_type_checking(node):
                if "#" not in lines[node.lineno - 1]:
                    unexplained.append(f"{path.relative_to(SOURCE)}:{node.lineno}")
                typing_only |= {id(sub) for sub in ast.walk(node)}
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
                module = ".".join(base + ([node.module] if node.module else []))
                # ``from pkg import sub`` imports the module pkg.sub; ``from pkg import name``, the package
                targets = [f"{module}.{alias.name}" if f"{module}.{alias.name}" in paths else module for alias in node.names]
            else:
                continue
            for target in targets:
                while target and target not in paths:
                    target = target.rpartition(".")[0]
                if target and target != name and target.startswith("robocodraw"):
                    graph[name].add(target)
    return graph, unexplained


def test_no_import_circle_anywhere():
    """No module imports, even lazily inside a function, one that imports it back; imports for type
    hints only stand behind ``if TYPE_CHECKING:`` with the reason on that line."""
    graph, unexplained = _import_graph()
    assert unexplained == [], "say on the `if TYPE_CHECKING:` line why the import is for types only"
    circles = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                circles.append(" -> ".join(path[path.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert circles == []
