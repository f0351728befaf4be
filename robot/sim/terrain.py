"""Terrain segments along x, their DART skeleton, and the ground truth under them.

A course is a list of segments laid one after another along +x: :class:`Flat`,
:class:`RoughGround` (the paper's cushions), :class:`Bumps` (the paper's
simulation), :class:`Steps` and :class:`Slope`. Each is a frozen dataclass of
plain numbers, so it is generated again, identically, from its parameters and
seed. :meth:`Terrain.from_segments` lays them out as simple solids, which are
both the DART geometry (:func:`build_skeleton`) and the ground truth the
simulator labels with (:meth:`Terrain.height_at`, :meth:`Terrain.slope_at`,
:meth:`Terrain.friction_at`, pure numpy).

The solids:

* the ground is a row of *columns*: boxes as wide as the ground
  (y in +-GROUND_HALF_WIDTH_M) whose tops are the local ground level, z = 0 on
  flat ground and behind and beyond the course. Each x range belongs to exactly
  one column rather than to one large ground box with the segments on top:
  coplanar tops would give every contact twice, once with the friction of the
  segment and once with that of the box, and DART would mix them;
* steps are columns with a higher top; a step spans the whole ground width,
  so the robot cannot walk round it;
* a slope is a box rotated about y whose top face is the inclined plane; it
  is thick enough that its lower faces lie inside the columns around it, so
  the surface is exactly the plane and has no gaps underneath;
* rough ground is many low axis-aligned boxes, and bumps are flat vertical
  cylinders, standing on their segment's level. All solids are shape nodes of
  one static body, which is faster than one skeleton per solid (1.3-1.4x,
  docs/dart_facts.md);
* soft rough ground (``RoughGround(soft=True)``, the paper's cushions) is the
  same boxes as sprung foam tiles: each box is a body of its own on a
  prismatic joint along z below the static body, whose spring and damper
  (:func:`tile_stiffness_n_per_m`, :func:`tile_damping_n_s_per_m`) the
  simulation applies at every step (``robot.sim.world``). The ground truth
  (:meth:`Terrain.height_at`) is their unloaded top; a tile pressed by a
  limb is lower by its deflection, a few millimetres at most.

The ground level never goes below z = 0 (a segment that would take it there
is refused), so the columns stand on nothing and the world needs no other
floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import dartpy as dart
import numpy as np

from falling_risk.errors import InvalidInputError
from robot.sim.body_spec import pad_damping_n_s_per_m

GROUND_HALF_WIDTH_M = 5.0  #: the ground, steps and slopes span y in [-this, this]
GROUND_DEPTH_M = 0.5  #: the ground columns reach down to z = -this
GROUND_MARGIN_M = 5.0  #: flat ground at z = 0 before the first and after the last segment
DEFAULT_FRICTION = 1.0  #: DART's own default, so terrain does not change results on flat ground
_RAMP_EMBED_M = 0.02  #: how far a slope's box reaches below the column under its lower end
#: The cushions' foam: a flexible polyurethane foam of 50 kg/m^3. Its modulus by Gibson and Ashby's
#: open-cell scaling E = E_s (rho / rho_s)^2 with the solid polyurethane's E_s = 50 MPa and
#: rho_s = 1200 kg/m^3: 87 kPa.
CUSHION_DENSITY_KG_M3 = 50.0
CUSHION_MODULUS_PA = 50e6 * (CUSHION_DENSITY_KG_M3 / 1200.0) ** 2
CUSHION_LOSS_FACTOR = 0.3  #: a flexible foam's loss factor, about twice a rubber's
#: The loaded area a tile's spring stands for [m^2]: a sole's (0.16 m x 0.10 m). Foam compresses under
#: the limb that presses it, not over the whole tile; a tile smaller than this uses its own area.
CUSHION_FOOTPRINT_M2 = 0.16 * 0.10
CUSHION_CARRIED_KG = 24.3  #: the load a tile's damping is set for: the robot on one sole


class InvalidTerrainError(InvalidInputError):
    """A segment parameter is out of range, or the ground would go below z = 0."""


def _number(key: str, value, low=-math.inf, high=math.inf, *, open_low=False) -> float:
    """``value`` as a float in [low, high] (or (low, high] with ``open_low``), or raise naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidTerrainError(f"{key}: expected a finite number, got {value!r}")
    if value < low or value > high or (open_low and value == low):
        interval = f"{'(' if open_low else '['}{low}, {high}]"
        raise InvalidTerrainError(f"{key}: must lie in {interval}, got {value!r}")
    return float(value)


def _numbers(key: str, values, low=-math.inf, high=math.inf, *, open_low=False) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise InvalidTerrainError(f"{key}: expected a list of numbers, got {values!r}")
    return tuple(_number(f"{key}[{i}]", v, low, high, open_low=open_low) for i, v in enumerate(values))


def _range(key: str, values, low=0.0) -> tuple[float, float]:
    pair = _numbers(key, values, low, open_low=True)
    if len(pair) != 2 or pair[0] > pair[1]:
        raise InvalidTerrainError(f"{key}: expected [low, high] with low <= high, got {values!r}")
    return pair


def _set(segment, key: str, value) -> None:
    object.__setattr__(segment, key, value)


@dataclass
class _Solids:
    """Solids in world coordinates, collected while laying out segments."""

    columns: list = field(default_factory=list)  # (x_min, x_max, top_z, friction)
    blocks: list = field(default_factory=list)  # (x_min, x_max, y_min, y_max, z_min, z_max, friction)
    tiles: list = field(default_factory=list)  # sprung blocks, the same layout
    cylinders: list = field(default_factory=list)  # (x, y, radius, z_min, z_max, friction)
    ramps: list = field(default_factory=list)  # (x_start, x_end, z_start, z_end, friction)


class _LevelGround:
    """A segment that ends at the level it starts at: one ground column, things on top."""

    @property
    def rise_m(self) -> float:
        """Ground level at the end minus at the start."""
        return 0.0

    def _lay(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        solids.columns.append((x0_m, x0_m + self.length_m, level_m, self.friction))
        self._lay_on_top(x0_m, level_m, solids)


@dataclass(frozen=True)
class Flat(_LevelGround):
    """Level ground.

    Examples
    --------
    >>> Flat(1.0, friction=0.6).rise_m
    0.0
    """

    kind: ClassVar[str] = "flat"
    length_m: float
    friction: float = DEFAULT_FRICTION

    def __post_init__(self):
        _set(self, "length_m", _number("length_m", self.length_m, 0.0, open_low=True))
        _set(self, "friction", _number("friction", self.friction, 0.0))

    def _lay_on_top(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        """Nothing lies on flat ground."""


@dataclass(frozen=True)
class RoughGround(_LevelGround):
    """Random low boxes on level ground, like the cushions of the paper's experiment.

    The paper's cushions are about 10 mm high, below what its laser resolves.
    The boxes are axis-aligned (so the ground truth stays a max over boxes),
    lie wholly inside the segment and a strip ``width_m`` wide about y = 0,
    and may overlap. Their number is ``density_per_m2`` times the strip's area.

    Examples
    --------
    >>> a, b = RoughGround(0.6, seed=1), RoughGround(0.6, seed=1)
    >>> np.array_equal(a.boxes_m(), b.boxes_m())  # the same seed gives the same cushions
    True
    >>> a.boxes_m().shape  # x_min, x_max, y_min, y_max, height from the segment start
    (12, 5)
    """

    kind: ClassVar[str] = "rough"
    length_m: float
    height_range_m: tuple[float, float] = (0.008, 0.012)
    size_range_m: tuple[float, float] = (0.10, 0.25)
    density_per_m2: float = 20.0
    width_m: float = 1.0
    seed: int = 0
    friction: float = DEFAULT_FRICTION
    soft: bool = False  #: sprung foam tiles (cushions) rather than rigid boxes (stones)

    def __post_init__(self):
        _set(self, "length_m", _number("length_m", self.length_m, 0.0, open_low=True))
        _set(self, "height_range_m", _range("height_range_m", self.height_range_m))
        _set(self, "size_range_m", _range("size_range_m", self.size_range_m))
        _set(self, "density_per_m2", _number("density_per_m2", self.density_per_m2, 0.0))
        _set(self, "width_m", _number("width_m", self.width_m, 0.0, 2 * GROUND_HALF_WIDTH_M, open_low=True))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InvalidTerrainError(f"seed: expected a non-negative integer, got {self.seed!r}")
        _set(self, "friction", _number("friction", self.friction, 0.0))
        if not isinstance(self.soft, bool):
            raise InvalidTerrainError(f"soft: expected true or false, got {self.soft!r}")
        if self.size_range_m[1] > min(self.length_m, self.width_m):
            raise InvalidTerrainError(
                f"size_range_m: boxes up to {self.size_range_m[1]} m do not fit the "
                f"{self.length_m} m x {self.width_m} m segment"
            )

    def boxes_m(self) -> np.ndarray:
        """The boxes, one row each: x_min, x_max, y_min, y_max, height [m], x from the segment start."""
        rng = np.random.default_rng(self.seed)
        count = round(self.density_per_m2 * self.length_m * self.width_m)
        size = rng.uniform(*self.size_range_m, size=(count, 2))
        height = rng.uniform(*self.height_range_m, size=count)
        x = rng.uniform(size[:, 0] / 2, self.length_m - size[:, 0] / 2)
        y = rng.uniform(size[:, 1] / 2 - self.width_m / 2, self.width_m / 2 - size[:, 1] / 2)
        return np.column_stack([x - size[:, 0] / 2, x + size[:, 0] / 2, y - size[:, 1] / 2, y + size[:, 1] / 2, height])

    def _lay_on_top(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        laid = solids.tiles if self.soft else solids.blocks
        for x_min, x_max, y_min, y_max, height in self.boxes_m():
            laid.append((x0_m + x_min, x0_m + x_max, y_min, y_max, level_m, level_m + height, self.friction))


@dataclass(frozen=True)
class Bumps(_LevelGround):
    """Flat round bumps on level ground, centred on y = 0: the paper's simulation.

    ``positions_m`` are the bump centres from the segment start; the paper's
    bumps are 10 mm high and 500 mm across.

    Examples
    --------
    >>> Bumps(2.0, positions_m=(0.5, 1.5)).diameter_m
    0.5
    """

    kind: ClassVar[str] = "bumps"
    length_m: float
    positions_m: tuple[float, ...] = ()
    height_m: float = 0.010
    diameter_m: float = 0.500
    friction: float = DEFAULT_FRICTION

    def __post_init__(self):
        _set(self, "length_m", _number("length_m", self.length_m, 0.0, open_low=True))
        _set(self, "height_m", _number("height_m", self.height_m, 0.0, open_low=True))
        _set(self, "diameter_m", _number("diameter_m", self.diameter_m, 0.0, open_low=True))
        radius = self.diameter_m / 2
        _set(self, "positions_m", _numbers("positions_m", self.positions_m, radius, self.length_m - radius))
        _set(self, "friction", _number("friction", self.friction, 0.0))

    def _lay_on_top(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        for x in self.positions_m:
            radius = self.diameter_m / 2
            solids.cylinders.append((x0_m + x, 0.0, radius, level_m, level_m + self.height_m, self.friction))


@dataclass(frozen=True)
class Steps:
    """A sequence of steps: the level changes by ``rises_m[i]`` where tread i begins.

    Positive rises go up, negative ones down. Each step spans the ground's
    whole width.

    Examples
    --------
    >>> s = Steps(rises_m=(0.05, -0.05), treads_m=(0.3, 0.3))  # a 50 mm platform
    >>> s.length_m, s.rise_m
    (0.6, 0.0)
    """

    kind: ClassVar[str] = "steps"
    rises_m: tuple[float, ...]
    treads_m: tuple[float, ...]
    friction: float = DEFAULT_FRICTION

    def __post_init__(self):
        _set(self, "rises_m", _numbers("rises_m", self.rises_m))
        _set(self, "treads_m", _numbers("treads_m", self.treads_m, 0.0, open_low=True))
        if not self.rises_m or len(self.rises_m) != len(self.treads_m):
            raise InvalidTerrainError(
                f"treads_m: expected one tread per rise ({len(self.rises_m)} rises, at least one), "
                f"got {len(self.treads_m)}"
            )
        _set(self, "friction", _number("friction", self.friction, 0.0))

    @property
    def length_m(self) -> float:
        """The sum of the treads."""
        return math.fsum(self.treads_m)

    @property
    def rise_m(self) -> float:
        """Ground level at the end minus at the start."""
        return math.fsum(self.rises_m)

    def _lay(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        for rise, tread in zip(self.rises_m, self.treads_m):
            level_m += rise
            solids.columns.append((x0_m, x0_m + tread, level_m, self.friction))
            x0_m += tread


@dataclass(frozen=True)
class Slope:
    """An inclined plane: a ramp of ``angle_rad``, a flat top, then optionally a ramp back down.

    ``ramp_m`` is the horizontal length of each ramp. A negative angle goes
    down first (the level must stay at or above z = 0).

    Examples
    --------
    >>> s = Slope(angle_rad=0.1, ramp_m=1.0, top_m=0.5)
    >>> round(s.rise_m, 4), s.length_m
    (0.1003, 1.5)
    >>> Slope(0.1, 1.0, 0.5, descend=True).length_m
    2.5
    """

    kind: ClassVar[str] = "slope"
    angle_rad: float
    ramp_m: float
    top_m: float = 0.0
    descend: bool = False
    friction: float = DEFAULT_FRICTION

    def __post_init__(self):
        _set(self, "angle_rad", _number("angle_rad", self.angle_rad, -math.pi / 4, math.pi / 4))
        _set(self, "ramp_m", _number("ramp_m", self.ramp_m, 0.0, open_low=True))
        _set(self, "top_m", _number("top_m", self.top_m, 0.0))
        if not isinstance(self.descend, bool):
            raise InvalidTerrainError(f"descend: expected true or false, got {self.descend!r}")
        _set(self, "friction", _number("friction", self.friction, 0.0))

    @property
    def length_m(self) -> float:
        """Ramp, top and (when descending) the second ramp."""
        return self.ramp_m * (2 if self.descend else 1) + self.top_m

    @property
    def rise_m(self) -> float:
        """Ground level at the end minus at the start."""
        return 0.0 if self.descend else self.ramp_m * math.tan(self.angle_rad)

    def _lay(self, x0_m: float, level_m: float, solids: _Solids) -> None:
        top = level_m + self.ramp_m * math.tan(self.angle_rad)
        x1, x2 = x0_m + self.ramp_m, x0_m + self.ramp_m + self.top_m
        solids.columns.append((x0_m, x1, min(level_m, top), self.friction))
        solids.ramps.append((x0_m, x1, level_m, top, self.friction))
        if self.top_m > 0:
            solids.columns.append((x1, x2, top, self.friction))
        if self.descend:
            solids.columns.append((x2, x2 + self.ramp_m, min(level_m, top), self.friction))
            solids.ramps.append((x2, x2 + self.ramp_m, top, level_m, self.friction))


Segment = Flat | RoughGround | Bumps | Steps | Slope
SEGMENT_TYPES: dict[str, type] = {t.kind: t for t in (Flat, RoughGround, Bumps, Steps, Slope)}  #: by TOML ``type``


def _merge(columns: list) -> list:
    """Join neighbouring columns of the same level and friction, so that fewer box edges meet."""
    merged = [list(columns[0])]
    for x_min, x_max, top, friction in columns[1:]:
        last = merged[-1]
        if math.isclose(last[2], top, abs_tol=1e-12) and last[3] == friction:
            last[1] = x_max
        else:
            merged.append([x_min, x_max, top, friction])
    return [tuple(c) for c in merged]


@dataclass(frozen=True, eq=False)
class Terrain:
    """Segments laid out along +x, as solids: DART geometry and ground truth at once.

    Build it with :meth:`from_segments`. Arrays hold one solid a row (world
    frame, metres): ``blocks`` (x_min, x_max, y_min, y_max, z_min, z_max,
    friction), ``cylinders`` (x, y, radius, z_min, z_max, friction) and
    ``ramps`` (x_start, x_end, z_start, z_end, friction; y spans the ground).
    ``soft`` marks the blocks that are sprung tiles (unloaded, as laid).

    Examples
    --------
    >>> t = Terrain.from_segments([Flat(0.5), Steps((0.05, -0.05), (0.3, 0.3)), Slope(0.1, 1.0)])
    >>> t.end_x_m
    2.1
    >>> t.height_at([0.2, 0.7, 1.1, 2.1], 0.0).round(4).tolist()
    [0.0, 0.05, 0.0, 0.1003]
    >>> round(float(t.slope_at(1.6, 0.0)), 3)
    0.1
    """

    segments: tuple
    start_x_m: float
    blocks: np.ndarray
    cylinders: np.ndarray
    ramps: np.ndarray
    soft: np.ndarray | None = None  #: (blocks,) bool; None: no soft blocks

    def __post_init__(self):
        if self.soft is None:
            object.__setattr__(self, "soft", np.zeros(len(self.blocks), dtype=bool))

    @classmethod
    def from_segments(cls, segments, start_x_m: float = 0.0) -> Terrain:
        """Lay ``segments`` one after another from ``start_x_m`` along +x, starting at level z = 0."""
        segments = tuple(segments)
        solids = _Solids()
        x, level = start_x_m, 0.0
        solids.columns.append((start_x_m - GROUND_MARGIN_M, start_x_m, 0.0, DEFAULT_FRICTION))
        for i, segment in enumerate(segments):
            laid = len(solids.columns)
            segment._lay(x, level, solids)
            lowest = min(top for _, _, top, _ in solids.columns[laid:])
            if lowest < -1e-9:
                raise InvalidTerrainError(
                    f"segments[{i}]: the ground level would go down to {lowest:.4g} m, below the floor at z = 0"
                )
            x += segment.length_m
            level += segment.rise_m
        solids.columns.append((x, x + GROUND_MARGIN_M, 0.0, DEFAULT_FRICTION))
        w = GROUND_HALF_WIDTH_M
        columns = [(x0, x1, -w, w, -GROUND_DEPTH_M, top, mu) for x0, x1, top, mu in _merge(solids.columns)]
        return cls(
            segments=segments,
            start_x_m=float(start_x_m),
            blocks=np.array(columns + solids.blocks + solids.tiles, dtype=float).reshape(-1, 7),
            cylinders=np.array(solids.cylinders, dtype=float).reshape(-1, 6),
            ramps=np.array(solids.ramps, dtype=float).reshape(-1, 5),
            soft=np.array([False] * (len(columns) + len(solids.blocks)) + [True] * len(solids.tiles)),
        )

    @property
    def end_x_m(self) -> float:
        """Where the last segment ends."""
        return self.start_x_m + math.fsum(s.length_m for s in self.segments)

    def height_at(self, x_m, y_m) -> np.ndarray:
        """Ground height [m] at (x, y): the top of the highest solid there; NaN off the ground.

        ``x_m`` and ``y_m`` broadcast against each other.
        """
        return self._surface(x_m, y_m)[0]

    def slope_at(self, x_m, y_m) -> np.ndarray:
        """Inclination [rad] of the ground along +x at (x, y), positive uphill; NaN off the ground.

        Only slopes incline: the top of a step, a bump or a cushion is level
        (their edges show up in :meth:`height_at`, not here).
        """
        return self._surface(x_m, y_m)[1]

    def friction_at(self, x_m, y_m) -> np.ndarray:
        """Friction coefficient of the surface at (x, y); NaN off the ground."""
        return self._surface(x_m, y_m)[2]

    def _surface(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        x, y = x[..., None], y[..., None]
        b, c, r = self.blocks, self.cylinders, self.ramps
        in_block = (x >= b[:, 0]) & (x <= b[:, 1]) & (y >= b[:, 2]) & (y <= b[:, 3])
        in_cylinder = (x - c[:, 0]) ** 2 + (y - c[:, 1]) ** 2 <= c[:, 2] ** 2
        in_ramp = (x >= r[:, 0]) & (x <= r[:, 1]) & (np.abs(y) <= GROUND_HALF_WIDTH_M)
        ramp_gradient = (r[:, 3] - r[:, 2]) / (r[:, 1] - r[:, 0])
        tops = np.concatenate(
            [
                np.where(in_block, b[:, 5], -np.inf),
                np.where(in_cylinder, c[:, 4], -np.inf),
                np.where(in_ramp, r[:, 2] + (x - r[:, 0]) * ramp_gradient, -np.inf),
            ],
            axis=-1,
        )
        gradients = np.concatenate([np.zeros(len(b) + len(c)), ramp_gradient])
        frictions = np.concatenate([b[:, 6], c[:, 5], r[:, 4]])
        top = np.argmax(tops, axis=-1)
        height = np.max(tops, axis=-1)
        off = ~np.isfinite(height)
        return tuple(np.where(off, np.nan, v) for v in (height, np.arctan(gradients[top]), frictions[top]))


def tile_stiffness_n_per_m(size_x_m: float, size_y_m: float, height_m: float) -> float:
    """Stiffness [N/m] of a cushion tile of that size: E A / h, A its area up to ``CUSHION_FOOTPRINT_M2``.

    Parameters
    ----------
    size_x_m, size_y_m : float
        The tile's extent [m].
    height_m : float
        Its thickness [m].

    Returns
    -------
    float
        The tile's stiffness along z [N/m] (1.4e5 N/m for a tile as large as a sole and 10 mm thick:
        1.7 mm under the whole robot).
    """
    return CUSHION_MODULUS_PA * min(size_x_m * size_y_m, CUSHION_FOOTPRINT_M2) / height_m


def tile_damping_n_s_per_m(stiffness_n_per_m: float) -> float:
    """Viscous damping [N s/m] equivalent to the foam's loss factor under the robot on one sole.

    c = eta k / omega, omega = sqrt(k / m), m = ``CUSHION_CARRIED_KG``.

    Parameters
    ----------
    stiffness_n_per_m : float
        The tile's stiffness [N/m].

    Returns
    -------
    float
        The damping coefficient [N s/m].
    """
    return pad_damping_n_s_per_m(stiffness_n_per_m, CUSHION_CARRIED_KG, CUSHION_LOSS_FACTOR)


def build_skeleton(terrain: Terrain, name: str = "terrain") -> dart.dynamics.Skeleton:
    """The terrain as one DART skeleton: one body welded to the world, one shape node per rigid solid.

    Each shape node has collision, dynamics (its segment's friction) and
    visual aspects. The body is named ``name`` too; contacts report it.
    Soft blocks (``terrain.soft``) are bodies of their own, ``{name}_tile_{i}``,
    each on a prismatic joint whose axis points down (positive: compressed);
    the skeleton is then mobile, and ``robot.sim.world.Simulation`` springs
    the tiles.

    Examples
    --------
    >>> skeleton = build_skeleton(Terrain.from_segments([Flat(1.0), Bumps(1.0, (0.5,))]))
    >>> skeleton.isMobile(), skeleton.getBodyNode(0).getNumShapeNodes()  # one ground column, one bump
    (False, 2)
    """
    skeleton = dart.dynamics.Skeleton(name)
    _, body = skeleton.createWeldJointAndBodyNodePair()
    body.setName(name)
    tiles = 0
    for (x_min, x_max, y_min, y_max, z_min, z_max, friction), soft in zip(terrain.blocks, terrain.soft):
        size = np.array([x_max - x_min, y_max - y_min, z_max - z_min])
        centre = np.array([x_max + x_min, y_max + y_min, z_max + z_min]) / 2
        if soft:
            _add_tile(body, f"{name}_tile_{tiles}", size, centre, friction)
            tiles += 1
        else:
            _add_shape(body, dart.dynamics.BoxShape(size), centre, np.eye(3), friction)
    for x, y, radius, z_min, z_max, friction in terrain.cylinders:
        shape = dart.dynamics.CylinderShape(radius, z_max - z_min)  # axis along z
        _add_shape(body, shape, np.array([x, y, (z_min + z_max) / 2]), np.eye(3), friction)
    for x_start, x_end, z_start, z_end, friction in terrain.ramps:
        angle = math.atan2(z_end - z_start, x_end - x_start)
        thickness = abs(z_end - z_start) * math.cos(angle) + _RAMP_EMBED_M
        rotation = np.array([[math.cos(angle), 0, -math.sin(angle)], [0, 1, 0], [math.sin(angle), 0, math.cos(angle)]])
        top_centre = np.array([(x_start + x_end) / 2, 0.0, (z_start + z_end) / 2])
        size = np.array([math.hypot(x_end - x_start, z_end - z_start), 2 * GROUND_HALF_WIDTH_M, thickness])
        _add_shape(body, dart.dynamics.BoxShape(size), top_centre - rotation[:, 2] * thickness / 2, rotation, friction)
    skeleton.setMobile(tiles > 0)
    return skeleton


def _add_tile(ground, name: str, size_m: np.ndarray, centre_m: np.ndarray, friction: float) -> None:
    """A foam tile of ``size_m`` centred at ``centre_m``, on a prismatic joint below the ``ground`` body."""
    props = dart.dynamics.PrismaticJointProperties()
    props.mName = name
    props.mAxis = np.array([0.0, 0.0, -1.0])
    transform = dart.math.Isometry3()
    transform.set_translation(centre_m)
    props.mT_ParentBodyToJoint = transform
    joint, tile = ground.createPrismaticJointAndBodyNodePair(
        props, dart.dynamics.BodyNodeProperties(dart.dynamics.BodyNodeAspectProperties(name)))
    mass = CUSHION_DENSITY_KG_M3 * float(np.prod(size_m))
    x, y, z = size_m
    tile.setMass(mass)
    tile.setMomentOfInertia(mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12,
                            0, 0, 0)
    _add_shape(tile, dart.dynamics.BoxShape(size_m), np.zeros(3), np.eye(3), friction)
    joint.setActuatorType(dart.dynamics.ActuatorType.SERVO)  # its force limits are the foam's: robot.sim.world


def _add_shape(body, shape, centre_m: np.ndarray, rotation: np.ndarray, friction: float) -> None:
    node = body.createShapeNode(shape)
    node.createVisualAspect()
    node.createCollisionAspect()
    node.createDynamicsAspect().setFrictionCoeff(float(friction))
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, centre_m
    node.setRelativeTransform(dart.math.Isometry3(pose))
