"""The library beneath the command line: ``import robocodraw as rcd``, the README's example, layering."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

import robocodraw as rcd

REPO = Path(__file__).resolve().parent.parent
PACKAGE = REPO / "src" / "robocodraw"
SAMPLE = PACKAGE / "data" / "examples" / "photo.jpg"


def _imported_modules(path: Path) -> set[str]:
    """Every module that ``path`` imports, absolute (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            found.add(base)
            found |= {f"{base}.{alias.name}" for alias in node.names}
    return found


def test_nothing_outside_cli_imports_the_cli():
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        inside_cli = "cli" in path.relative_to(PACKAGE).parts[:1]
        if inside_cli or path == PACKAGE / "__main__.py":
            continue
        if any(m == "robocodraw.cli" or m.startswith("robocodraw.cli.") for m in _imported_modules(path)):
            offenders.append(str(path.relative_to(REPO)))
    assert offenders == [], f"library modules importing robocodraw.cli: {offenders}"


def test_stage_packages_do_not_import_orchestration_evaluation_or_the_booth():
    stages = ("face", "style", "contours", "strokes", "parts", "planning", "robot")
    above = ("robocodraw.pipeline", "robocodraw.booth", "robocodraw.evaluation", "robocodraw.cli")
    offenders = []
    for stage in stages:
        for path in sorted((PACKAGE / stage).rglob("*.py")):
            offenders += [f"{path.relative_to(REPO)} imports {m}" for m in _imported_modules(path)
                          if any(m == a or m.startswith(a + ".") for a in above)]
    assert offenders == []


def test_robot_stage_imports_the_planner_only_for_the_time_objective():
    """The robot's programs, backends and exports need no planner; only ``robot/time_plan.py`` drives
    it, with the board's prices. The planner knows no robot (it is given prices)."""
    offenders = [str(p.relative_to(REPO)) for p in sorted((PACKAGE / "robot").rglob("*.py"))
                 if p.name != "time_plan.py" and any(m.startswith("robocodraw.planning") for m in _imported_modules(p))]
    assert offenders == []
    planner = [str(p.relative_to(REPO)) for p in sorted((PACKAGE / "planning").rglob("*.py"))
               if any(m.startswith("robocodraw.robot") for m in _imported_modules(p))]
    assert planner == []


def test_import_robocodraw_is_light():
    code = ("import sys, robocodraw as rcd; rcd.Drawing, rcd.Plan, rcd.RobocodrawError, rcd.__version__; "
            "print(' '.join(m for m in ('torch', 'numba', 'cv2', 'click', 'robocodraw.cli') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == ""


def test_public_names_have_docstrings():
    for name in rcd.__all__:
        value = getattr(rcd, name)
        if callable(value):
            assert value.__doc__ and value.__doc__.strip(), name


def test_photo_array_to_plan_and_svg_without_the_disk(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    gray = np.full((96, 96), 255, np.uint8)
    gray[20:76, 30:33] = 0
    gray[46:49, 20:80] = 0
    lines, drawing = rcd.sketch(gray)
    plan = rcd.plan(drawing, rcd.Solver.GREEDY)
    svg = rcd.plan_to_svg(plan)
    assert isinstance(drawing, rcd.Drawing) and isinstance(plan, rcd.Plan) and len(plan.order) == len(drawing)
    assert svg.startswith("<svg") and svg.count("<polyline") + svg.count("<circle") >= len(drawing)
    assert list(tmp_path.iterdir()) == []


def test_draw_in_memory_refuses_a_robot_without_a_folder():
    import pytest

    with pytest.raises(rcd.RobocodrawError, match="run folder"):
        rcd.draw(np.zeros((8, 8, 3), np.uint8), config=rcd.DrawConfig(robot="ur:10.0.0.1"))


def test_readme_python_example_runs(tmp_path, monkeypatch):
    readme = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert len(blocks) == 1 and "robocodraw.cli" not in blocks[0]
    shutil.copy(SAMPLE, tmp_path / "photo.jpg")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    assert isinstance(namespace["plan"], rcd.Plan)
    result = namespace["result"]
    assert result.out_dir is None and result.plan is not None
    assert set(result.summary["finished"]) == {"align", "contours", "strokes", "plan", "program"}  # no avatar by default
    assert 5 < result.summary["estimated_drawing_s"]["chosen"] < 120  # the number the README prints
    assert sorted(p.name for p in tmp_path.iterdir()) == ["photo.jpg", "plan.svg"]


# Blocks the training and evaluation packages as if they were not installed (the base install).
_BASE_INSTALL = """
import sys
class _NotInstalled:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('torch', 'numba', 'llvmlite', 'dlib', 'safetensors', 'cairosvg'):
            raise ImportError(f'No module named {name!r}')
sys.meta_path.insert(0, _NotInstalled())
"""


def test_drawing_serving_and_the_vpype_plugin_need_no_torch_numba_or_dlib():
    code = _BASE_INSTALL + f"""
import robocodraw as rcd
result = rcd.draw(rcd.load_photo({str(SAMPLE)!r}))
assert 5 <= result.summary['strokes'] <= 50, result.summary['strokes']
import robocodraw.booth.app, robocodraw.cli.serve  # the booth draws with draw_photo, as above
import vpype_cli
from robocodraw.vpype_plugin import robocodraw_command
print('ok', result.summary['strokes'])
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.startswith("ok"), done.stderr[-2000:]


def test_without_torch_a_torch_only_model_and_a_paper_solver_say_what_to_install(tmp_path):
    from robocodraw.style.inference import default_model_dir

    shutil.copytree(default_model_dir(), tmp_path / "model")
    (tmp_path / "model" / "g_xy.onnx").unlink()
    code = _BASE_INSTALL + f"""
from robocodraw.cli.main import main
sys.argv = ['robocodraw', 'avatar', {str(SAMPLE)!r}, '--model', {str(tmp_path / 'model')!r}, '--out', {str(tmp_path / 'a.png')!r}]
main()
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "g_xy.onnx" in done.stderr and "export-model" in done.stderr and "robocodraw[train]" in done.stderr
    strokes = tmp_path / "s.json"
    rcd.Drawing(64, 64, [np.array([[1.0, 1.0], [9.0, 9.0]]), np.array([[20.0, 5.0], [30.0, 40.0]])]).save(strokes)
    code = _BASE_INSTALL + f"""
from robocodraw.cli.main import main
sys.argv = ['robocodraw', 'plan', {str(strokes)!r}, '--solver', 'rkga-lk', '--out', {str(tmp_path / 'p')!r}]
main()
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "robocodraw[solvers]" in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_dir_lists_the_public_names_only():
    names = dir(rcd)
    assert {"draw", "align_face", "sketch_likeness", "Drawing", "__version__"} <= set(names)
    assert not {"Any", "TYPE_CHECKING", "annotations", "importlib"} & set(names)
