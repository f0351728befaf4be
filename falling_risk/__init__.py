"""Falling Risk: the Bayesian network of Kobayashi et al., exact and fast.

>>> import falling_risk
>>> model = falling_risk.paper_model()
>>> model.gaits
('biped', 'quadruped')
"""

from falling_risk.bundled import default_model
from falling_risk.compiled import CompiledEvaluator
from falling_risk.errors import InvalidInputError, InvalidMeasurementError, InvalidModelError, RoundedTableWarning
from falling_risk.handset import paper_model
from falling_risk.limits import GaitLimits, Measurement
from falling_risk.model import FallingRiskModel
from falling_risk.persistence import load_model, reseal_model, save_model
from falling_risk.structure import NetworkStructure

__all__ = [
    "CompiledEvaluator",
    "FallingRiskModel",
    "GaitLimits",
    "InvalidInputError",
    "InvalidMeasurementError",
    "InvalidModelError",
    "Measurement",
    "NetworkStructure",
    "RoundedTableWarning",
    "default_model",
    "load_model",
    "paper_model",
    "reseal_model",
    "save_model",
]
