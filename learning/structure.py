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
each reading becomes its most probable state under eq. 2
(:func:`learning.base.most_probable_states`: X_i = 1 when Pr(X_i = 1) > 1/2,
that is ``|x_i|`` over 0.674 sigma_i), with the sigma of the row's gait. The
CPTs of the structure found are then fitted on the readings themselves
(:mod:`learning.em`), and structures are compared on held-out rows by
:meth:`learning.em.SoftEvidenceEM.score`, the mean log Pr(Y, Z | x, gait)
that the fitted model gives them.

:class:`StructureSearch` is an estimator like the other learners (a
hyper-parameter constructor, ``fit(rows)``, the result in ``structure_``),
so that every learner of :mod:`learning` is called one way; it predicts
nothing itself.
"""

from __future__ import annotations

import pandas as pd
from pgmpy.causal_discovery import ExpertKnowledge, HillClimbSearch
from sklearn.base import BaseEstimator

from falling_risk.limits import GaitLimits
from falling_risk.structure import NetworkStructure
from learning.base import InvalidTrainingDataError, most_probable_states

#: The factor of the commanded speed: latent (the simulator labels no "too fast"), its one parent x7.
SPEED_FACTOR = "Y4"


def allowed_edges(measured, factors, fall: str = "Z", gait: str = "gait") -> set[tuple[str, str]]:
    """Every edge the layering permits: X -> Y, gait -> Y, Y -> Z, gait -> Z.

    Parameters
    ----------
    measured : iterable of str
        The measured nodes X.
    factors : iterable of str
        The factor nodes Y.
    fall : str
        The fall node Z.
    gait : str
        The gait node.

    Returns
    -------
    set of tuple of str
        Every permitted (parent, child) edge.

    Examples
    --------
    >>> sorted(allowed_edges(("X1",), ("Y1",)))
    [('X1', 'Y1'), ('Y1', 'Z'), ('gait', 'Y1'), ('gait', 'Z')]
    """
    return ({(x, y) for x in measured for y in factors} | {(gait, y) for y in factors}
            | {(y, fall) for y in factors} | {(gait, fall)})


class StructureSearch(BaseEstimator):
    """The layered structure of highest ``scoring`` on the training table.

    Parameters
    ----------
    limits : GaitLimits
        The measured nodes and the sigma of eq. 3 per gait.
    factors : tuple of str, default ("Y1", "Y2", "Y3")
        The factor nodes; each must be labelled in the rows.
    scoring : str, default "bdeu"
        A pgmpy discrete structure score: "bdeu", "k2", "bic-d", ...
    max_indegree : int or None, default 4
        At most this many parents per node (a CPT of Z with more grows as 2**n).

    Attributes
    ----------
    structure_ : NetworkStructure
        The structure found.

    Examples
    --------
    >>> from falling_risk import paper_model
    >>> hand_set = paper_model()
    >>> rows = hand_set.network.simulate(20_000, seed=0, show_progress=False)  # X as states 0/1
    >>> rows = rows.astype({n: int for n in rows.columns if n != "gait"}).astype({"gait": str})
    >>> search = StructureSearch(hand_set.limits).fit(rows)  # states as readings: 1 is far over any sigma
    >>> search.structure_ == hand_set.structure
    True
    """

    def __init__(self, limits: GaitLimits, factors: tuple[str, ...] = ("Y1", "Y2", "Y3"), *, scoring: str = "bdeu",
                 max_indegree: int | None = 4):
        self.limits = limits
        self.factors = factors
        self.scoring = scoring
        self.max_indegree = max_indegree

    def fit(self, rows: pd.DataFrame) -> StructureSearch:
        """Search the structures within the layers on ``rows``.

        Parameters
        ----------
        rows : pandas.DataFrame
            One column per measured node of ``limits`` (raw readings),
            ``gait`` (names), every factor and ``Z`` (0/1).

        Returns
        -------
        StructureSearch
            The estimator itself.
        """
        measured, factors = tuple(self.limits.nodes), tuple(self.factors)
        missing = [c for c in (*measured, *factors, "Z", "gait") if c not in rows.columns]
        if missing:
            raise InvalidTrainingDataError(f"rows: missing column(s) {missing}")
        data = most_probable_states(rows, self.limits)[[*measured, *factors, "Z", "gait"]].astype(str)
        search = HillClimbSearch(scoring_method=self.scoring, max_indegree=self.max_indegree, return_type="dag",
                                 show_progress=False,
                                 expert_knowledge=ExpertKnowledge(search_space=allowed_edges(measured, factors),
                                                                  required_edges=[("gait", "Z")]))
        graph = search.fit(data).causal_graph_
        order = (*measured, *factors, "Z", "gait")
        parents = {node: tuple(sorted(graph.predecessors(node), key=order.index)) for node in (*factors, "Z")}
        self.structure_ = NetworkStructure(measured=measured, factors=factors, parents=parents)
        return self


def with_speed_factor(structure: NetworkStructure, speed_node: str) -> NetworkStructure:
    """``structure`` with the measured node ``speed_node`` and a factor :data:`SPEED_FACTOR` on it, a parent of Z.

    The commanded speed changes no labelled factor (the simulator's Y1..Y3 are errors and terrain), but it
    changes how often a step with those factors falls: on foam and rough ground a step's fall rate rises with
    speed (docs/learning.md). A factor of its own, as a parent of Z beside the others, lets Z's table take
    that up with each of them. It is latent, so EM fits it (:class:`learning.em.SoftEvidenceEM` takes rows
    that label some factors), starting from Y4 = X7 read as its most probable state.

    Parameters
    ----------
    structure : NetworkStructure
        A structure without ``speed_node``.
    speed_node : str
        The measured node of the commanded speed (X7).

    Returns
    -------
    NetworkStructure

    Examples
    --------
    >>> s = with_speed_factor(NetworkStructure.paper(), "X7")
    >>> s.measured[-1], s.parents["Y4"], s.parents["Z"]
    ('X7', ('X7',), ('Y1', 'Y2', 'Y3', 'Y4', 'gait'))
    """
    fall_parents = [p for p in structure.parents_of(structure.fall) if p != structure.gait]
    return NetworkStructure(measured=(*structure.measured, speed_node), factors=(*structure.factors, SPEED_FACTOR),
                            parents={**structure.parents, SPEED_FACTOR: (speed_node,),
                                     structure.fall: (*fall_parents, SPEED_FACTOR, structure.gait)},
                            fall=structure.fall, gait=structure.gait)
