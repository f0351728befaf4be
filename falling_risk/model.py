"""FallingRiskModel: the pgmpy network, its gait limits, and the compiled evaluator."""

from __future__ import annotations

from itertools import product
from typing import Mapping

import numpy as np

from falling_risk.compiled import CompiledEvaluator
from falling_risk.errors import InvalidMeasurementError, InvalidModelError
from falling_risk.evidence import check_measurements, raise_non_finite
from falling_risk.limits import GaitLimits
from falling_risk.network import build_network, check_network
from falling_risk.structure import NetworkStructure

ON_MISSING = ("raise", "worst_case")


class FallingRiskModel:
    """Falling Risk S(a) = Pr(Z = 1 | x, a) for every gait a (paper eq. 1-5).

    The pgmpy network is the model; a :class:`CompiledEvaluator` derived from
    its CPTs answers the queries. Treat :attr:`network` as read-only: after
    changing CPTs, build a new model from the changed network.

    Parameters
    ----------
    network : pgmpy.models.DiscreteBayesianNetwork
    structure : NetworkStructure
        Node roles; its parents must match the network's.
    limits : GaitLimits
        x_max per gait and measured node (eq. 3). Its gaits are the states
        of the gait node and the column order of every result.
    cpt_source : str
        Where the CPTs come from, for example ``"hand-set"`` or ``"learned"``.
    factor_meanings : mapping of str to str, optional
        What each factor node Y stands for.

    Examples
    --------
    >>> from falling_risk import paper_model
    >>> model = paper_model()
    >>> s = model.risk([0.01, 0.005, 0.02, 0.05, 0.0, 0.0])
    >>> sorted(s), s["biped"] > s["quadruped"]
    (['biped', 'quadruped'], True)
    """

    def __init__(
        self,
        network,
        structure: NetworkStructure,
        limits: GaitLimits,
        *,
        cpt_source: str,
        factor_meanings: Mapping[str, str] | None = None,
    ):
        if limits.nodes != structure.measured:
            raise InvalidModelError(
                f"gait limits cover nodes {list(limits.nodes)}, "
                f"but the structure measures {list(structure.measured)}"
            )
        check_network(network, structure, limits.gaits)
        self._network = network
        self.structure = structure
        self.limits = limits
        self.cpt_source = cpt_source
        self.factor_meanings = dict(factor_meanings or {})
        self._evaluator = CompiledEvaluator(network, structure, limits)

    @classmethod
    def from_tables(
        cls,
        structure: NetworkStructure,
        limits: GaitLimits,
        p_true: Mapping[str, np.ndarray],
        **metadata,
    ) -> "FallingRiskModel":
        """Build from Pr(node = 1 | parents) tables (see :func:`build_network`)."""
        return cls(build_network(structure, limits.gaits, p_true), structure, limits, **metadata)

    @property
    def network(self):
        """The underlying pgmpy ``DiscreteBayesianNetwork``."""
        return self._network

    @property
    def evaluator(self) -> CompiledEvaluator:
        """The compiled evaluator, for callers that validate their input upstream."""
        return self._evaluator

    @property
    def gaits(self) -> tuple[str, ...]:
        """Gait names, in the column order of every result."""
        return self.limits.gaits

    def evidence(self, x) -> np.ndarray:
        """Eq. 2-3: Pr(X_i = 1) per gait, shape (..., n_gaits, n_measured)."""
        x = check_measurements(x, self.structure.measured)
        p = self._evaluator.probabilities(x)
        return p.reshape(*x.shape[:-1], *p.shape[1:])

    def risk(self, x, gait: str | None = None):
        """Falling Risk for one measurement vector.

        Returns a dict gait -> S, or the float S(gait) when ``gait`` is given.
        """
        x = check_measurements(x, self.structure.measured)
        if x.ndim != 1:
            raise InvalidMeasurementError(f"measurements: expected one vector, got shape {x.shape}; use risk_batch")
        s = self._evaluator.risk(x, threads=1)[0]
        if gait is None:
            return dict(zip(self.gaits, s.tolist()))
        return float(s[self._gait_index(gait)])

    def risk_batch(self, x, on_missing: str = "raise") -> np.ndarray:
        """Falling Risk for a batch: measurements (..., n_measured) -> (..., n_gaits).

        Any leading shape works, for example (horizon steps, n_measured) for
        one control cycle or (rows, horizon steps, n_measured) for a log.

        Parameters
        ----------
        on_missing : {"raise", "worst_case"}
            What a NaN or infinite reading means. ``"raise"`` (default): an
            error naming the node and row. ``"worst_case"``: a sensor dropout;
            the missing X_i may be anything, so the row's risk is the maximum
            of S over every Pr(X_i = 1) in [0, 1] for the missing nodes. S is
            multilinear in each Pr(X_i = 1), so that maximum is reached at a
            vertex and is computed exactly: the risk can only go up, whatever
            the CPTs, and it is never NaN.
        """
        if on_missing not in ON_MISSING:
            raise ValueError(f"on_missing: expected one of {ON_MISSING}, got {on_missing!r}")
        x = check_measurements(x, self.structure.measured, require_finite=False)
        rows = x.reshape(-1, x.shape[-1])
        if np.isfinite(rows).all():
            s = self._evaluator.risk(rows)
        elif on_missing == "raise":
            raise_non_finite(rows, self.structure.measured)
        else:
            s = self._worst_case_risk(rows)
        return s.reshape(*x.shape[:-1], len(self.gaits))

    def factor_probabilities(self, x) -> np.ndarray:
        """Pr(Y_i = 1) per gait (eq. 5), shape (..., n_gaits, n_factors)."""
        x = check_measurements(x, self.structure.measured)
        q = self._evaluator.factor_probabilities(x)
        return q.reshape(*x.shape[:-1], *q.shape[1:])

    def save(self, path, format: str = "xmlbif"):
        """Save as a network file plus metadata; see :func:`falling_risk.persistence.save_model`."""
        from falling_risk.persistence import save_model

        return save_model(self, path, format=format)

    @classmethod
    def load(cls, path) -> "FallingRiskModel":
        """Load a saved model; see :func:`falling_risk.persistence.load_model`."""
        from falling_risk.persistence import load_model

        return load_model(path)

    def _gait_index(self, gait: str) -> int:
        if gait not in self.gaits:
            raise InvalidMeasurementError(f"gait: unknown gait {gait!r}; known gaits are {list(self.gaits)}")
        return self.gaits.index(gait)

    def _worst_case_risk(self, rows: np.ndarray) -> np.ndarray:
        finite = np.isfinite(rows)
        s = np.empty((len(rows), len(self.gaits)))
        complete = finite.all(axis=1)
        if complete.any():
            s[complete] = self._evaluator.risk(rows[complete])
        for row in np.flatnonzero(~complete):
            missing = np.flatnonzero(~finite[row])
            p = self._evaluator.probabilities(np.where(finite[row], rows[row], 0.0))
            vertices = np.array(list(product((0.0, 1.0), repeat=len(missing))))
            p = np.repeat(p, len(vertices), axis=0)
            p[:, :, missing] = vertices[:, None, :]
            s[row] = self._evaluator.risk_from_probabilities(p).max(axis=0)
        return s
