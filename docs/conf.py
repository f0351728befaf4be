"""Sphinx configuration for the Falling Risk documentation."""

import importlib.util
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

project = "falling-risk"
author = "falling-risk contributors"
extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True  # an Attributes section lists fields, not objects that a property would document again
myst_enable_extensions = ["dollarmath", "amsmath"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
html_theme = "furo" if importlib.util.find_spec("furo") else "alabaster"
# scikit-learn generates set_*_request methods on every estimator; they are its API, not ours.
autodoc_default_options = {
    "exclude-members": "set_fit_request, set_partial_fit_request, set_predict_proba_request, set_score_request",
}
autodoc_typehints = "description"
