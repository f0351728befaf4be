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
        """The structure of the paper's Fig. 4.

        Returns
        -------
        NetworkStructure
            X1..X6, Y1..Y3 (each with two X parents) and Z with parents Y1, Y2, Y3 and the gait.
        """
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
        """Parents of ``node`` (empty for a root).

        Parameters
        ----------
        node : str
            A node name.

        Returns
        -------
        tuple of str
            Its parents, in the order of :attr:`parents`.
        """
        return self.parents.get(node, ())

    def edges(self) -> list[tuple[str, str]]:
        """Directed edges (parent, child), children in node order.

        Returns
        -------
        list of tuple of str
            One (parent, child) pair per edge.
        """
        return [(p, n) for n in self.nodes for p in self.parents_of(n)]

    def factor_blocks(self) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
        """The factors grouped into blocks that share no measured parent: [(factors, their measured parents)].

        The X nodes are independent roots, so given the readings two blocks
        are independent: the compiled evaluator takes the product of their
        moments (eq. 4 is that product when every Y_i is its own block, as in
        Fig. 4), and EM sums each block's hidden X out on its own. Factors and
        measured nodes keep the structure's order; a block formed by merging
        comes after the blocks left as they were.

        Returns
        -------
        list of tuple
            One (factors, measured parents) pair of tuples of node names per block.

        Examples
        --------
        >>> NetworkStructure.paper().factor_blocks()
        [(('Y1',), ('X1', 'X2')), (('Y2',), ('X3', 'X4')), (('Y3',), ('X5', 'X6'))]
        >>> NetworkStructure(("X1", "X2"), ("Y1", "Y2", "Y3"),
        ...                  {"Y1": ("X1",), "Y2": ("X2",), "Y3": ("X1",), "Z": ("Y1", "Y2", "Y3")}).factor_blocks()
        [(('Y2',), ('X2',)), (('Y1', 'Y3'), ('X1',))]
        """
        blocks: list[tuple[set, set]] = []
        for factor in self.factors:
            xs = {p for p in self.parents_of(factor) if p in self.measured}
            joined = [b for b in blocks if b[1] & xs]
            merged = ({factor}.union(*(b[0] for b in joined)), xs.union(*(b[1] for b in joined)))
            blocks = [b for b in blocks if b not in joined] + [merged]
        return [(tuple(f for f in self.factors if f in ys), tuple(x for x in self.measured if x in xs))
                for ys, xs in blocks]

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
