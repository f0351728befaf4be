"""The models that ship in ``data/models``.

``DEFAULT_MODEL`` (``data/models/learned``) was learned from falls in the
DART simulation: its S(a) is the probability of a fall within 5 s.
``python -m learning.train default --out data/models/learned --workers 2``
makes it again (about an hour on 2 cores; the episodes go to
``data/models/learned/episodes``, which git ignores); its evaluation
report, calibration curves and campaign config lie beside it.
``HANDSET_MODEL`` is the paper's Fig. 4 with the hand-set CPTs of
:func:`falling_risk.paper_model`, kept for comparison.

>>> from falling_risk import default_model
>>> default_model().cpt_source.startswith("learned")
True
"""

from __future__ import annotations

from pathlib import Path

from falling_risk.model import FallingRiskModel
from falling_risk.persistence import load_model

MODELS_DIR = Path(__file__).resolve().parent.parent / "data" / "models"
DEFAULT_MODEL = MODELS_DIR / "learned" / "model"
HANDSET_MODEL = MODELS_DIR / "paper_handset"


def default_model() -> FallingRiskModel:
    """The shipped model learned in simulation: the default of the demo and of ``falling_risk`` users."""
    return load_model(DEFAULT_MODEL)
