"""The network's structure as data: node roles plus a parent list per node.

The paper's Fig. 4 is one instance (:meth:`NetworkStructure.paper`); a learned
structure is another instance and goes through the same code path. The
layering every structure must respect is the one the evaluator relies on:

* measured nodes X are binary roots (their marginal is set by eq. 2);
* factor nodes Y are binary, with parents among X and the gait;
* the fall node Z is binary, with parents among Y and the gait;
* the gait node is a root with one state per gait.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from falling_risk.errors import InvalidModelError


@dataclass(frozen=True)
class NetworkStructure:
    """Which node plays which role, and each node's parents.

    Parameters
    ----------
    measured : tuple of str
        Measured nodes X, in the order of the measurement vector x.
    factors : tuple of str
        Direct falling factors Y.
    parents : mapping of str to tuple of str
        Parents of every factor node and of the fall node (roots may be
        omitted).
    fall : str
        The fall node Z.
    gait : str
        The gait node.

    Examples
    --------
    >>> s = NetworkStructure.paper()
    >>> s.parents["Y1"], s.parents["Z"]
    (('X1', 'X2'), ('Y1', 'Y2', 'Y3', 'gait'))
    """

    measured: tuple[str, ...]
    factors: tuple[str, ...]
    parents: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    fall: str = "Z"
    gait: str = "gait"

    def __post_init__(self) -> None:
        object.__setattr__(self, "measured", tuple(self.measured))
        object.__setattr__(self, "factors", tuple(self.factors))
        object.__setattr__(
            self, "parents", {n: tuple(p) for n, p in dict(self.parents).items() if len(p)}
        )
        self._validate()

    @classmethod
    def paper(cls) -> "NetworkStructure":
        """The structure of the paper's Fig. 4."""
        return cls(
            measured=("X1", "X2", "X3", "X4", "X5", "X6"),
            factors=("Y1", "Y2", "Y3"),
            parents={
                "Y1": ("X1", "X2"),
                "Y2": ("X3", "X4"),
                "Y3": ("X5", "X6"),
                "Z": ("Y1", "Y2", "Y3", "gait"),
            },
        )

    @property
    def nodes(self) -> tuple[str, ...]:
        """Every node: measured, factors, fall, gait."""
        return (*self.measured, *self.factors, self.fall, self.gait)

    def parents_of(self, node: str) -> tuple[str, ...]:
        """Parents of ``node`` (empty for a root)."""
        return self.parents.get(node, ())

    def edges(self) -> list[tuple[str, str]]:
        """Directed edges (parent, child), children in node order."""
        return [(p, n) for n in self.nodes for p in self.parents_of(n)]

    def _validate(self) -> None:
        names = self.nodes
        if not self.measured:
            raise InvalidModelError("structure: 'measured' must name at least one node")
        if not self.factors:
            raise InvalidModelError("structure: 'factors' must name at least one node")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InvalidModelError(f"structure: node names used twice: {duplicates}")
        unknown = sorted(set(self.parents) - set(names))
        if unknown:
            raise InvalidModelError(f"structure: 'parents' lists unknown nodes {unknown}")
        allowed = {
            **{x: () for x in self.measured},
            self.gait: (),
            **{y: (*self.measured, self.gait) for y in self.factors},
            self.fall: (*self.factors, self.gait),
        }
        for node in names:
            for parent in self.parents_of(node):
                if parent not in allowed[node]:
                    raise InvalidModelError(
                        f"structure: edge {parent} -> {node} breaks the X -> Y -> Z "
                        f"layering (parents of {node!r} may only be {list(allowed[node])})"
                    )
            if len(set(self.parents_of(node))) != len(self.parents_of(node)):
                raise InvalidModelError(
                    f"structure: parents of {node!r} repeat a node: {self.parents_of(node)}"
                )
