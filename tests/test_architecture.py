"""The layers import one way (docs/architecture.md), read off the source with ``ast``, and the DART-free parts
import without dartpy."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("falling_risk", "robot", "learning")

#: (importer prefix, imported prefix, why it is forbidden)
FORBIDDEN = [
    ("falling_risk", "robot", "the core is usable without the robot"),
    ("falling_risk", "learning", "the core is usable without learning"),
    ("robot", "learning", "learning sits on top of the robot"),
    ("robot.locomotion", "robot.sim", "the locomotion layer sees Falling Risk only, never the simulation"),
    ("robot.locomotion", "robot.gait", "the locomotion layer knows no walker"),
    ("robot.locomotion", "robot.episode", "the locomotion layer knows no episode"),
    ("robot.locomotion", "dartpy", "the locomotion layer runs without DART"),
    ("robot.sim", "robot.gait", "the world knows no gait"),
    ("robot.sim", "robot.episode", "the world knows no episode"),
    ("robot.sim", "robot.locomotion", "the world knows no decision layer"),
    ("robot.sim", "robot.estimation", "the world knows no robot software"),
    ("robot.gait", "robot.episode", "a walker knows no episode"),
    ("robot.gait", "robot.locomotion", "a walker takes commands, it does not decide them"),
    ("robot.gait", "robot.sim.world", "a walker sees the state estimate, never the simulator"),
    ("robot.gait", "robot.sim.hardware", "a walker sees the state estimate, not the raw readings"),
    ("robot.estimation", "robot.sim.world", "the estimator sees sensor readings only, never the simulator"),
    ("robot.estimation", "robot.sim.hardware", "the estimator takes readings, whatever made them"),
    ("robot.estimation", "robot.gait", "the estimate knows no walker"),
    ("robot.estimation", "robot.episode", "the estimate knows no episode"),
    ("robot.estimation", "robot.locomotion", "the estimate knows no decision layer"),
    ("robot.locomotion", "robot.estimation", "the locomotion layer sees Falling Risk only"),
]
#: In learning, only the campaign (making simulation data), the online-learning runs and the command line import
#: the robot.
ROBOT_USERS_IN_LEARNING = ("learning.campaign", "learning.online.runs", "learning.cli")
#: Modules that must import without dartpy.
DART_FREE = ("falling_risk", "falling_risk.cli", "robot.locomotion", "robot.locomotion.analysis", "robot.gait.lipm",
             "robot.estimation.attitude",
             "robot.gait.kinematics", "robot.sim.body_spec", "learning.base", "learning.baselines", "learning.cpt",
             "learning.em", "learning.classifier", "learning.structure", "learning.evaluation", "learning.online",
             "learning.online.counts", "learning.online.em", "learning.online.labels", "learning.online.checkpoint")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, at the top or inside a function, relative imports resolved."""
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def _sources():
    return sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py"))


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


IMPORTS = {_module_name(p): _imports(p) for p in _sources()}


def test_the_source_tree_is_read():
    assert {"falling_risk.model", "robot.locomotion.layer", "robot.sim.world", "learning.cpt"} <= set(IMPORTS)
    assert "falling_risk.model" in IMPORTS["falling_risk"]  # the reader sees what __init__ imports


@pytest.mark.parametrize("importer, imported, why", FORBIDDEN, ids=[f"{a}-x->{b}" for a, b, _ in FORBIDDEN])
def test_imports_point_one_way(importer, imported, why):
    breaking = sorted(f"{module} imports {name}" for module, names in IMPORTS.items() if _within(module, importer)
                      for name in names if _within(name, imported))
    assert not breaking, f"{why}: {breaking}"


def test_in_learning_only_the_campaign_and_the_command_line_import_the_robot():
    breaking = sorted(f"{module} imports {name}" for module, names in IMPORTS.items()
                      if _within(module, "learning") and not any(_within(module, p) for p in ROBOT_USERS_IN_LEARNING)
                      for name in names if _within(name, "robot"))
    assert not breaking, breaking


def test_the_dart_free_modules_import_with_dartpy_blocked():
    code = ("import sys; sys.modules['dartpy'] = None\n"
            + "".join(f"import {module}\n" for module in DART_FREE))
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr


def test_tests_import_helpers_from_helper_modules_not_from_each_other():
    tests = sorted((ROOT / "tests").glob("test_*.py"))
    importing = sorted(f"{p.name} imports {name}" for p in tests for name in _imports(p)
                       if name.split(".")[0].startswith("test_"))
    assert not importing, importing
