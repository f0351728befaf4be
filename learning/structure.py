"""The network's structure learned from labelled rows, within the layers the core relies on.

The paper's Fig. 4 "tree structure is obtained by offline learning via
simulations". Here pgmpy's hill climbing (``pgmpy.causal_discovery.
HillClimbSearch``) searches the structures that keep the layering of
:mod:`falling_risk.structure`: measured nodes X and the gait are roots, a
factor Y has parents among X and the gait, the fall node Z among Y and the
gait, and the gait always points into Z. Everything else is outside the
search space, so the result is a :class:`NetworkStructure` that goes
through the core's code path unchanged.

Structure search needs complete, discrete rows, and X is never observed:
each reading becomes its most probable state under eq. 2 (X_i = 1 when
Pr(X_i = 1) > 1/2, that is |x_i| over 0.674 sigma_i), with the sigma of the
row's gait. The CPTs of the structure found are then fitted on the readings
themselves (:mod:`learning.em`), and structures are compared on held-out
rows by :func:`held_out_log_likelihood`, the mean log Pr(Y, Z | x, gait)
that model gives them.
"""

from __future__ import annotations

import pandas as pd
from pgmpy.causal_discovery import ExpertKnowledge, HillClimbSearch

from falling_risk.evidence import probability_true
from falling_risk.limits import GaitLimits
from falling_risk.model import FallingRiskModel
from falling_risk.structure import NetworkStructure
from learning.em import SoftEvidenceEM


def most_probable_states(rows: pd.DataFrame, limits: GaitLimits) -> pd.DataFrame:
    """``rows`` with each measured reading replaced by its most probable X state (0/1) under eq. 2."""
    p = probability_true(rows[list(limits.nodes)].to_numpy(dtype=float), limits.x_max_of(rows["gait"]) / 2)
    return rows.assign(**{node: (p[:, i] > 0.5).astype(int) for i, node in enumerate(limits.nodes)})


def allowed_edges(measured, factors, fall: str = "Z", gait: str = "gait") -> set[tuple[str, str]]:
    """Every edge the layering permits: X -> Y, gait -> Y, Y -> Z, gait -> Z."""
    return ({(x, y) for x in measured for y in factors} | {(gait, y) for y in factors}
            | {(y, fall) for y in factors} | {(gait, fall)})


def learn_structure(rows: pd.DataFrame, limits: GaitLimits, factors=("Y1", "Y2", "Y3"), *, scoring: str = "bdeu",
                    max_indegree: int | None = 4) -> NetworkStructure:
    """The layered structure of highest ``scoring`` on ``rows`` (readings, gait, labelled factors and Z).

    Parameters
    ----------
    rows : pandas.DataFrame
        One column per measured node of ``limits`` (raw readings), ``gait``
        (names), every factor and ``Z`` (0/1).
    limits : GaitLimits
        The measured nodes and the sigma of eq. 3 per gait.
    scoring : str
        A pgmpy discrete structure score: "bdeu", "k2", "bic-d", ...
    max_indegree : int, optional
        At most this many parents per node (a CPT of Z with more grows as 2**n).
    """
    measured = tuple(limits.nodes)
    missing = [c for c in (*measured, *factors, "Z", "gait") if c not in rows.columns]
    if missing:
        raise ValueError(f"rows: missing column(s) {missing}")
    data = most_probable_states(rows, limits)[[*measured, *factors, "Z", "gait"]].astype(str)
    search = HillClimbSearch(scoring_method=scoring, max_indegree=max_indegree, return_type="dag", show_progress=False,
                             expert_knowledge=ExpertKnowledge(search_space=allowed_edges(measured, factors),
                                                              required_edges=[("gait", "Z")]))
    graph = search.fit(data).causal_graph_
    order = (*measured, *factors, "Z", "gait")
    parents = {node: tuple(sorted(graph.predecessors(node), key=order.index)) for node in (*factors, "Z")}
    return NetworkStructure(measured=measured, factors=tuple(factors), parents=parents)


def held_out_log_likelihood(model: FallingRiskModel, rows: pd.DataFrame) -> float:
    """Mean log Pr(Y, Z | x, gait) of ``rows`` under ``model`` (the factors' columns used if present)."""
    return SoftEvidenceEM(model, max_iterations=0).fit(rows).log_likelihood_[0]
