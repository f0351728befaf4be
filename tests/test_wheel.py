"""Install anywhere: the wheel, installed into a fresh virtual environment, works from outside the checkout.

The wheel is built from a copy of the files git knows (tracked, or new and
not ignored), so nothing left over in the checkout (an ``episodes/`` folder,
a stale ``build/``) can make it pass. pip installs it with its declared
dependencies only (from its cache when it has them): the extras, pytest
included, stay out, so an import the wheel does not declare fails here.
"""

import json
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("falling_risk", "learning", "robot")

pytestmark = pytest.mark.slow


def _source_files() -> list[str]:
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.splitlines()
    return [name for name in listed if (ROOT / name).is_file()]


def _run(*command, cwd, timeout=900) -> str:
    result = subprocess.run([str(c) for c in command], cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, f"{' '.join(map(str, command))}\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel, python of a fresh venv with the wheel installed, a folder outside the checkout)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs the git checkout, to build from the files git knows")
    base = tmp_path_factory.mktemp("wheel")
    source = base / "source"
    for name in _source_files():
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, source / name)
    _run(sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", base / "dist", ".", cwd=source)
    wheel = next((base / "dist").glob("*.whl"))
    _run(sys.executable, "-m", "venv", base / "venv", cwd=base)
    python = base / "venv" / "bin" / "python"
    _run(python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", wheel, cwd=base)
    elsewhere = base / "elsewhere"
    elsewhere.mkdir()
    return wheel, python, elsewhere


def test_the_wheel_holds_every_module_and_every_bundled_file(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    files = _source_files()
    modules = [name for name in files if name.startswith(tuple(f"{p}/" for p in PACKAGES)) and name.endswith(".py")]
    data = [f"falling_risk/{name}" for name in files if name.startswith("data/")]
    assert len(modules) > 40 and len(data) > 15
    assert sorted(set(modules) - names) == [] and sorted(set(data) - names) == []


def test_installed_it_loads_the_bundled_model_a_course_and_a_campaign_from_anywhere(installed):
    _, python, elsewhere = installed
    code = textwrap.dedent("""
        import json, falling_risk
        from robot.sim.course import load_course
        from learning.campaign import load_campaign_config
        model = falling_risk.default_model()
        print(json.dumps({"core": falling_risk.__file__, "source": model.cpt_source,
                          "risk": model.risk([0.01, 0.005, 0.02, 0.05, 0.0, 0.0, 0.04]),  # x7: 0.08 m/s
                          "goal_m": load_course("paper_experiment").goal_m,
                          "episodes": load_campaign_config("tiny").episodes}))
    """)
    found = json.loads(_run(python, "-c", code, cwd=elsewhere).splitlines()[-1])
    assert Path(found["core"]).is_relative_to(python.parents[1]) and not Path(found["core"]).is_relative_to(ROOT)
    assert found["source"].startswith("learned from campaign 'default'")
    assert found["goal_m"] == 2.5 and found["episodes"] > 0
    import falling_risk  # the same model as the checkout's, to the last bit

    assert found["risk"] == falling_risk.default_model().risk([0.01, 0.005, 0.02, 0.05, 0.0, 0.0, 0.04])


def test_installed_the_command_line_runs_the_demo_and_lists_every_command(installed, tmp_path):
    _, python, elsewhere = installed
    tool = python.parent / "falling-risk"
    listing = _run(tool, "--help", cwd=elsewhere)
    for command in ("demo", "episode", "course", "fig5", "campaign", "train"):
        assert f"    {command} " in listing
    printed = _run(tool, "demo", "--out", "out", cwd=elsewhere)
    from falling_risk.demo import run

    assert (elsewhere / "out" / "summary.txt").read_text() == run(out_dir=tmp_path) + "\n"
    assert (elsewhere / "out" / "risk.png").read_bytes()[:4] == b"\x89PNG"
    rows = len((ROOT / "data" / "measurements" / "demo_walk.csv").read_text().splitlines()) - 1  # less the header
    assert printed.startswith(f"Falling Risk over {rows} samples")
