"""The parameters of strategies I and II: the paper's Table I as typed defaults.

Every value is checked when the object is made, with an error that names the
key; :meth:`LocomotionParameters.from_toml` adds the file's name. The paper
leaves four choices open; their defaults and reasons:

``penalty_at_zero_risk`` (sets r)
    Eq. 8 asks only that V0(S = 0) be close to 0. V0(0) / R0 =
    -1 / (1 + exp(r D)), so r = ln(1 / eps - 1) / D for a chosen eps: with
    Table I's D = 1/2 the default eps = 1e-6 gives r = 27.6. r is also the steepness of
    the penalty, and with it the biped shows the three regions of the paper's
    Fig. 5 over its whole speed range (see ``docs/locomotion.md``).
``speed_step_fraction`` (delta v)
    Eq. 13 changes the speed by one step delta v; the default is v_b0 / 16,
    so crossing the speed range [v_b0 / 2, 3 v_b0 / 2] takes 16 decisions.
``reward_resolution``
    The paper holds the speed in its region (iii) because "variation of R by
    delta v is zero because of rounding errors", C_R being the coefficient
    that keeps useful differences above that rounding. Here a choice must
    beat the current one (the gait in use, or holding the speed) by more than
    this many reward units to be taken; 0.1 unit is 0.1 mm/s of basic reward
    at C_R = 1000. A dead band rather than rounding, so that the choice does
    not flip with where a rounding boundary happens to fall.
``speed_range``
    Table I's [v_b0 / 2, 3 v_b0 / 2], as fractions of v_b0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Mapping

import tomli_w

from falling_risk.errors import InvalidInputError
from robot.tomlfile import load_toml


class InvalidParameterError(InvalidInputError):
    """A locomotion parameter is out of its range or of the wrong type."""


def _table_i_speeds() -> dict[str, float]:
    return {"biped": 0.080, "quadruped": 0.025}


@dataclass(frozen=True)
class LocomotionParameters:
    """Table I of the paper (defaults) and the choices it leaves open.

    Parameters
    ----------
    reward_coefficient : float
        C_R of eq. 7: the basic reward is C_R v(a), v in m/s; positive.
    past_discount : float
        gamma_R of eq. 6, the weight of the past reward, in [0, 1].
    future_discount : float
        gamma_S of eq. 6, the weight of the risk predicted n steps ahead, in [0, 1].
    transition_discount : float
        gamma_T of eq. 7, the discount of the basic reward of a gait other than the current one, in [0, 1].
    horizon_steps : int
        N, the predicted steps n = 0..N; at least 0.
    speed_influence_mps : float, optional
        C_v of eq. 10 [m/s], at least 0; None means C_v = v_b (Table I), so the risk shift is dv in m/s.
    basis_speed_discount : float
        gamma_v of the EMA of eq. 15, in [0, 1].
    transition_time_s : float
        T_trans, the duration of a gait transition [s]; positive.
    initial_speed_mps : mapping of str to float
        v_b0 per gait [m/s], positive; its keys are the gaits, in order.
    speed_range : tuple of float
        (low, high): v_n stays in [low v_b0, high v_b0]; 0 < low <= 1 <= high and low < high.
    stability_demand : float
        D of eq. 11, the risk at which the penalty is half the basic reward, in (0, 1].
    penalty_at_zero_risk : float
        ``|V0(S = 0)| / R0`` of eq. 8, in (0, 0.5); it sets the steepness r (:attr:`penalty_steepness`).
    speed_step_fraction : float
        delta v / v_b0 of eq. 13, positive and at most high - low of ``speed_range``.
    reward_resolution : float
        A lead of at most this many reward units (C_R times m/s) is a tie (eq. 9); at least 0.

    Raises
    ------
    InvalidParameterError
        If a value is out of its range or of the wrong type; the message names the key.

    Examples
    --------
    >>> p = LocomotionParameters()
    >>> p.reward_coefficient, p.horizon_steps, round(p.penalty_steepness, 1)
    (1000.0, 16, 27.6)
    >>> p.speed_limits_mps("biped")
    (0.04, 0.12)
    """

    reward_coefficient: float = 1000.0  #: C_R
    past_discount: float = 0.3  #: gamma_R, weight of the past reward
    future_discount: float = 0.7  #: gamma_S, weight of the predicted risk n steps ahead
    transition_discount: float = 0.8  #: gamma_T, basic-reward discount of another gait
    horizon_steps: int = 16  #: N, predicted steps n = 0..N
    speed_influence_mps: float | None = None  #: C_v; None means C_v = v_b (Table I)
    basis_speed_discount: float = 0.5  #: gamma_v, of the EMA in eq. 15
    transition_time_s: float = 12.0  #: T_trans
    initial_speed_mps: Mapping[str, float] = field(default_factory=_table_i_speeds)  #: v_b0 per gait
    speed_range: tuple[float, float] = (0.5, 1.5)  #: v_n in [low v_b0, high v_b0]
    stability_demand: float = 0.5  #: D of eq. 11
    penalty_at_zero_risk: float = 1e-6  #: ``|V0(S = 0)| / R0``, which sets r
    speed_step_fraction: float = 1 / 16  #: delta v / v_b0
    reward_resolution: float = 0.1  #: a lead of at most this many reward units is a tie

    def __post_init__(self) -> None:
        object.__setattr__(self, "initial_speed_mps", dict(self.initial_speed_mps))
        object.__setattr__(self, "speed_range", tuple(self.speed_range))
        _check(self)

    @property
    def gaits(self) -> tuple[str, ...]:
        """The gaits with an initial speed, in order."""
        return tuple(self.initial_speed_mps)

    @property
    def penalty_steepness(self) -> float:
        """r of eq. 8, from V0(S = 0) / R0 = -penalty_at_zero_risk at the stability demand D."""
        return math.log(1 / self.penalty_at_zero_risk - 1) / self.stability_demand

    def speed_limits_mps(self, gait: str) -> tuple[float, float]:
        """[v_b0 / 2, 3 v_b0 / 2] by default (Table I's v_n).

        Parameters
        ----------
        gait : str
            A gait of :attr:`initial_speed_mps`.

        Returns
        -------
        tuple of float
            The lowest and the highest commanded speed v_n [m/s].

        Raises
        ------
        InvalidParameterError
            If the gait has no initial speed.
        """
        v_b0 = self._initial(gait)
        return self.speed_range[0] * v_b0, self.speed_range[1] * v_b0

    def speed_step_mps(self, gait: str) -> float:
        """delta v of eq. 13.

        Parameters
        ----------
        gait : str
            A gait of :attr:`initial_speed_mps`.

        Returns
        -------
        float
            The speed step delta v [m/s].

        Raises
        ------
        InvalidParameterError
            If the gait has no initial speed.
        """
        return self.speed_step_fraction * self._initial(gait)

    def _initial(self, gait: str) -> float:
        if gait not in self.initial_speed_mps:
            raise InvalidParameterError(
                f"initial_speed_mps: no speed for gait {gait!r}; gaits are {list(self.gaits)}"
            )
        return self.initial_speed_mps[gait]

    @classmethod
    def from_toml(cls, path) -> "LocomotionParameters":
        """Read parameters from a TOML file; missing keys keep their defaults.

        Parameters
        ----------
        path : str or os.PathLike
            A TOML file whose top-level keys are field names (as :meth:`to_toml` writes).

        Returns
        -------
        LocomotionParameters

        Raises
        ------
        InvalidParameterError
            If the file cannot be read or parsed, or a key or value is bad; the message names the file.
        """
        return load_toml(path, cls.from_dict, InvalidParameterError)

    @classmethod
    def from_dict(cls, data: Mapping) -> "LocomotionParameters":
        """Parameters from a mapping with the field names as keys.

        Parameters
        ----------
        data : mapping
            Field name to value; a missing field keeps its default.

        Returns
        -------
        LocomotionParameters

        Raises
        ------
        InvalidParameterError
            If a key is unknown or a value is bad.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidParameterError(f"unknown keys {unknown}; known keys are {sorted(known)}")
        return cls(**data)

    def to_toml(self, path) -> None:
        """Write every parameter to a TOML file (C_v only when it is set).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (replaced if it exists); :meth:`from_toml` reads it back.
        """
        data = {k: v for k, v in asdict(self).items() if v is not None}
        data["speed_range"] = list(self.speed_range)
        Path(path).write_text(tomli_w.dumps(data), encoding="utf-8")


def _check(p: LocomotionParameters) -> None:
    def number(key, low=-math.inf, high=math.inf, closed=(True, True), integer=False):
        value = getattr(p, key)
        kind = int if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
            raise InvalidParameterError(f"{key}: expected a finite {'integer' if integer else 'number'}, got {value!r}")
        above = value >= low if closed[0] else value > low
        below = value <= high if closed[1] else value < high
        if not (above and below):
            interval = f"{'[' if closed[0] else '('}{low}, {high}{']' if closed[1] else ')'}"
            raise InvalidParameterError(f"{key}: must lie in {interval}, got {value!r}")

    number("reward_coefficient", 0, closed=(False, True))
    for key in ("past_discount", "future_discount", "transition_discount", "basis_speed_discount"):
        number(key, 0, 1)
    number("horizon_steps", 0, integer=True)
    if p.speed_influence_mps is not None:
        number("speed_influence_mps", 0)
    number("transition_time_s", 0, closed=(False, True))
    number("stability_demand", 0, 1, closed=(False, True))
    number("penalty_at_zero_risk", 0, 0.5, closed=(False, False))
    number("speed_step_fraction", 0, closed=(False, True))
    number("reward_resolution", 0)
    if not p.initial_speed_mps:
        raise InvalidParameterError("initial_speed_mps: at least one gait needs a speed")
    for gait, speed in p.initial_speed_mps.items():
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) or speed <= 0:
            raise InvalidParameterError(f"initial_speed_mps[{gait!r}]: must be a positive speed, got {speed!r}")
    if len(p.speed_range) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in p.speed_range):
        raise InvalidParameterError(f"speed_range: expected two finite numbers, got {p.speed_range!r}")
    low, high = p.speed_range
    if not 0 < low < high:
        raise InvalidParameterError(f"speed_range: need 0 < low < high, got {p.speed_range!r} (the range is empty)")
    if not low <= 1 <= high:
        raise InvalidParameterError(f"speed_range: must contain 1 (the initial speed v_b0), got {p.speed_range!r}")
    if p.speed_step_fraction > high - low:
        raise InvalidParameterError(
            f"speed_step_fraction: {p.speed_step_fraction!r} is wider than the speed range {p.speed_range!r}"
        )
