"""The paper's default model with hand-set noisy-OR CPTs.

The paper publishes no CPTs. Until they are learned from simulated falls,
these stand in: every factor and the fall node is a noisy-OR of its parents,
Pr(child = 1 | parents) = 1 - (1 - leak) * prod_j (1 - link_j) ** parent_j.
A link is the chance that one true parent alone makes the child true; the leak
is the chance that the child is true with no true parent. The values encode
only the qualitative claims of the paper: every factor raises the risk, the
environment ahead (Y3) matters most to the biped, and the quadruped is the
more stable gait. The model's ``cpt_source`` says ``"hand-set"``.
"""

from __future__ import annotations

import numpy as np

from falling_risk.errors import InvalidModelError
from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from falling_risk.structure import NetworkStructure

PAPER_FACTOR_MEANINGS = {
    "Y1": "internal model error (ZMP and COG tracking)",
    "Y2": "posture error (torso tilt and rate)",
    "Y3": "environmental factor (slope and step ahead)",
}

#: (links per parent, leak) for each factor node, parents in Fig. 4 order.
HANDSET_FACTORS = {
    "Y1": ((0.5, 0.4), 0.01),
    "Y2": ((0.5, 0.4), 0.01),
    "Y3": ((0.6, 0.9), 0.005),
}

#: (links for Y1, Y2, Y3, leak) of the fall node, per gait.
HANDSET_FALL = {
    "biped": ((0.4, 0.5, 0.8), 0.01),
    "quadruped": ((0.15, 0.2, 0.1), 0.002),
}


def noisy_or(links, leak: float) -> np.ndarray:
    """Pr(child = 1 | parents) of a noisy-OR, one binary axis per parent.

    Examples
    --------
    >>> noisy_or((0.5, 0.8), leak=0.0).tolist()
    [[0.0, 0.8], [0.5, 0.9]]
    """
    p_false = np.full((2,) * len(links), 1.0 - leak)
    for axis, link in enumerate(links):
        shape = [1] * len(links)
        shape[axis] = 2
        p_false = p_false * np.array([1.0, 1.0 - link]).reshape(shape)
    return 1.0 - p_false


def paper_model(limits: GaitLimits | None = None) -> FallingRiskModel:
    """The Fig. 4 network with hand-set noisy-OR CPTs.

    Parameters
    ----------
    limits : GaitLimits, optional
        x_max table; defaults to :meth:`GaitLimits.paper`. Its gaits must be
        ``biped`` and ``quadruped``, the gaits the CPTs are set for.

    Returns
    -------
    FallingRiskModel
        The model, its ``cpt_source`` ``"hand-set"``.
    """
    limits = limits or GaitLimits.paper()
    unknown = sorted(set(limits.gaits) - set(HANDSET_FALL))
    if unknown:
        raise InvalidModelError(f"limits: hand-set CPTs exist only for {sorted(HANDSET_FALL)}, not {unknown}")
    structure = NetworkStructure.paper()
    p_true = {node: noisy_or(links, leak) for node, (links, leak) in HANDSET_FACTORS.items()}
    p_true[structure.fall] = np.stack(
        [noisy_or(*HANDSET_FALL[gait]) for gait in limits.gaits], axis=-1
    )
    return FallingRiskModel.from_tables(
        structure, limits, p_true, cpt_source="hand-set", factor_meanings=PAPER_FACTOR_MEANINGS
    )
