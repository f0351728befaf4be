"""Rows drawn from a known model, and flat starts for EM: the data of the learning tests."""

import numpy as np
import pandas as pd

from falling_risk import paper_model
from falling_risk.evidence import probability_true
from falling_risk.network import conditional_true, node_states

MODEL = paper_model()
STRUCTURE = MODEL.structure
MEASURED = list(STRUCTURE.measured)


def sampled_rows(n_rows, seed=0, model=MODEL):
    """Rows drawn from ``model`` itself: x, then X from eq. 2, Y and Z from the CPTs."""
    rng = np.random.default_rng(seed)
    gaits = model.gaits
    gait = rng.integers(0, len(gaits), n_rows)
    x = np.abs(rng.normal(0.0, 1.0, (n_rows, len(MEASURED)))) * np.stack([model.limits.sigma(g) for g in gaits])[gait]
    states = node_states(STRUCTURE, gaits)
    value = {"gait": gait}
    p = probability_true(x, np.stack([model.limits.sigma(g) for g in gaits])[gait])
    for i, node in enumerate(MEASURED):
        value[node] = (rng.random(n_rows) < p[:, i]).astype(int)
    for node in (*STRUCTURE.factors, STRUCTURE.fall):
        table = conditional_true(model.network, node, STRUCTURE.parents_of(node), states)
        value[node] = (rng.random(n_rows) < table[tuple(value[q] for q in STRUCTURE.parents_of(node))]).astype(int)
    rows = pd.DataFrame(x, columns=MEASURED).assign(gait=np.array(gaits)[gait], Z=value["Z"])
    return rows.assign(**{y: value[y] for y in STRUCTURE.factors})


def flat_model(structure=STRUCTURE, p_true=0.3):
    """A model of ``structure`` and the hand-set x_max whose every CPT entry Pr(node = 1 | parents) is ``p_true``."""
    shapes = {node: tuple(len(MODEL.gaits) if p == "gait" else 2 for p in structure.parents_of(node))
              for node in (*structure.factors, structure.fall)}
    return type(MODEL).from_tables(structure, MODEL.limits, {n: np.full(s, p_true) for n, s in shapes.items()},
                                   cpt_source="test")
