"""The documentation builds with Sphinx without a warning: every page, and the API reference from the docstrings."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def test_the_docs_build_without_a_warning(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    result = subprocess.run([sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q", "-b", "html",
                             str(ROOT / "docs"), str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-4000:]
    api = (tmp_path / "api.html").read_text(encoding="utf-8")
    for name in ("FallingRiskModel.risk_batch", "load_model", "run_episode", "LocomotionLayer", "CPTEstimator"):
        assert name in api
