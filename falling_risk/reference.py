"""Reference Falling Risk by pgmpy's VariableElimination, for tests and benchmarks.

Eq. 2 *sets* the marginal Pr(X_i = 1) = p_i, while soft evidence in pgmpy is a
likelihood that multiplies the node's prior. The reference therefore queries a
copy of the network whose X priors are uniform, with the virtual evidence
[1 - p_i, p_i]: the posterior of X_i is then exactly p_i. It answers one query
per (row, gait), so it is slow: use :class:`FallingRiskModel` in a loop.
"""

from __future__ import annotations

import logging

import numpy as np
from pgmpy.factors.discrete import TabularCPD
from pgmpy.inference import VariableElimination

from falling_risk.network import BINARY_STATES


class ReferenceInference:
    """S(a) by exact inference in pgmpy, from the same network as the model.

    Parameters
    ----------
    model : FallingRiskModel
    """

    def __init__(self, model):
        self.model = model
        structure = model.structure
        network = model.network.copy()
        network.remove_cpds(*[network.get_cpds(x) for x in structure.measured])
        network.add_cpds(*[_binary_cpd(x, 0.5) for x in structure.measured])
        self._engine = VariableElimination(network)

    def risk(self, x) -> np.ndarray:
        """S(a) for rows of measurements: (n_rows, n_measured) -> (n_rows, n_gaits)."""
        return self.probability_true(self.model.structure.fall, x)

    def probability_true(self, node: str, x) -> np.ndarray:
        """Pr(node = 1 | x, gait = a) for every row and gait: (n_rows, n_gaits)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        p = self.model.evidence(x)  # (n_rows, n_gaits, n_measured)
        out = np.empty((len(x), len(self.model.gaits)))
        pgmpy_log = logging.getLogger("pgmpy")
        level = pgmpy_log.level
        pgmpy_log.setLevel(logging.ERROR)  # each query "replaces" the virtual-evidence CPDs
        try:
            self._query_rows(node, p, out)
        finally:
            pgmpy_log.setLevel(level)
        return out

    def _query_rows(self, node: str, p: np.ndarray, out: np.ndarray) -> None:
        structure = self.model.structure
        for row in range(len(p)):
            for g, gait in enumerate(self.model.gaits):
                evidence = [_binary_cpd(n, p[row, g, j]) for j, n in enumerate(structure.measured)]
                factor = self._engine.query(
                    [node],
                    evidence={structure.gait: gait},
                    virtual_evidence=evidence,
                    show_progress=False,
                )
                out[row, g] = factor.get_value(**{node: BINARY_STATES[1]})


def _binary_cpd(node: str, p_true: float) -> TabularCPD:
    return TabularCPD(node, 2, [[1 - p_true], [p_true]], state_names={node: list(BINARY_STATES)})
