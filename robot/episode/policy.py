"""What the robot does at a decision point: keep a schedule, or ask the locomotion layer.

The episode runner calls a policy at every decision point of the gait in use
(double support for the biped, all four limbs down for the crawl) with a
:class:`DecisionPoint`, and gets back a :class:`Decision`: the gait to use
and the speed of the next step. Two policies:

* :class:`SpeedSchedule`: a fixed gait at a constant speed, or a speed that
  is a function of time (open loop, for campaigns and comparisons);
* :class:`LocomotionPolicy`: the paper's closed loop. It predicts the
  measurement vector of every gait over the next N + 1 steps (the current
  errors x1..x4, x5, x6 from the laser at the positions that gait would
  reach, and x7, the gait's speed, for a Falling Risk that reads it), reads
  Falling Risk for all of them in one call, and runs strategy II
  (:meth:`LocomotionLayer.update`) and strategy I
  (:meth:`LocomotionLayer.select`). On a Falling Risk that reads the speed,
  strategy II weighs each speed it may choose by the risk at that speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from falling_risk.limits import errors_in_other_gait
from robot.episode.measurements import MEASUREMENTS, SPEED, speed_reading_mps
from robot.locomotion.forecast import committed_risk, window_steps
from robot.locomotion.layer import LocomotionLayer
from robot.locomotion.parameters import LocomotionParameters
from robot.sim.laser import Scan, step_edges_x_m, terrain_ahead


@dataclass(frozen=True)
class DecisionPoint:
    """What the robot knows at a decision point.

    Parameters
    ----------
    time_s : float
        The simulation time [s].
    gait : str
        The gait in use.
    speed_mps : float
        The speed the walker is commanded now [m/s].
    cog_x_m : float
        The robot's centre of gravity along the course, x [m] from the start.
    errors : numpy.ndarray
        x1..x4 (ZMP error [m], COG error [m], tilt error [rad], tilt rate [rad/s]) averaged over the samples
        since the last decision point, shape (4,).
    scan : Scan or None
        The latest laser scan (None before the first one).
    """

    time_s: float
    gait: str
    speed_mps: float
    cog_x_m: float
    errors: np.ndarray
    scan: Scan | None


@dataclass(frozen=True)
class Decision:
    """The gait and the speed [m/s] of the next step, and what they were decided on (for the log).

    Parameters
    ----------
    gait : str
        The gait to walk in; another than the one in use makes the robot stop and change to it.
    speed_mps : float
        The speed of the next step [m/s].
    details : dict
        Column name -> value, added to the decision's row in ``Episode.decisions`` (empty by default).
    """

    gait: str
    speed_mps: float
    details: dict = field(default_factory=dict)


class SpeedSchedule:
    """A fixed gait at a speed that is a constant or a function of time [s] -> [m/s].

    Parameters
    ----------
    gait : str
        The gait of every decision.
    speed_mps : float or callable
        A constant speed [m/s], or a function of the decision point's time [s] -> speed [m/s].

    Examples
    --------
    >>> policy = SpeedSchedule("biped", lambda t: 0.04 if t < 10 else 0.08)
    >>> policy.decide(DecisionPoint(12.0, "biped", 0.04, 0.5, np.zeros(4), None)).speed_mps
    0.08
    """

    def __init__(self, gait: str, speed_mps: float | Callable[[float], float]):
        self.gait = gait
        self.speed = speed_mps if callable(speed_mps) else (lambda _t: float(speed_mps))

    def decide(self, point: DecisionPoint) -> Decision:
        """The schedule's gait, at its speed at the decision point's time.

        Parameters
        ----------
        point : DecisionPoint
            The decision point; only its time is read.

        Returns
        -------
        Decision
            The gait and the speed [m/s] of the next step, no details.
        """
        return Decision(self.gait, float(self.speed(point.time_s)))


class LocomotionPolicy:
    """Strategies I and II of the paper on the simulated robot.

    Parameters
    ----------
    forecast : RiskForecast
        Falling Risk of every gait from per-gait horizon measurements, for
        example ``FallingRiskForecast(falling_risk.load_model(...))``. Its
        ``columns``, if it has them, say which readings it takes: x1..x6, or
        x1..x7 (x7 the speed, :func:`~robot.episode.measurements.speed_reading_mps`).
    step_length_m : dict
        Per gait, a function speed [m/s] -> how far [m] that gait advances in
        one time step k (between two of its decision points): the biped's
        step length is speed x step period, the crawl advances half its
        stride per COG shift (0.05 m up to 0.025 m/s, longer above:
        :meth:`~robot.gait.crawl.CrawlWalker.step_length_m`). Step n of the
        horizon lands n + 1 such lengths ahead of the robot, where the laser
        reads its x5 and x6, as the episode log reads the next step's.
    params : LocomotionParameters
        Table I.
    initial_gait : str
    gait_selection, speed_adjustment : bool
        Strategy I and strategy II on or off, to compare as the paper does.
    commitment_m : float, optional
        For a forecast of the risk of one step: the level ground [m] a change of gait covers
        (:data:`robot.gait.transition.TRANSITION_GROUND_M`). The layer then decides on
        :func:`~robot.locomotion.forecast.committed_risk`, the risk over the steps of gait a within that
        distance from step n, forecast as far beyond the horizon as it needs, and is offered no other gait
        where that ground ahead of the COG does not read level (:meth:`change_fits`). None (the default): on
        the forecast as it is, and a change anywhere, the paper's case.
    typical_errors : mapping of str to sequence of float, optional
        Per gait, the x1..x4 it usually reads, all positive (a learned model's
        :attr:`~falling_risk.FallingRiskModel.typical_readings`): a gait not in use is forecast on them, scaled
        as the gait in use reads against its own. None (the default): on the errors it last had in use (see
        :meth:`horizon_measurements`).
    transition_cog_m : mapping of str to float, optional
        Per gait, how far ahead of the soles' middle the COG stands [m] when a change of gait has entered it
        (:func:`robot.gait.switcher.transition_cog_ahead_m`). A change keeps the soles where they are, so a gait
        not in use is forecast from the COG now moved by its value less that of the gait in use. None (the
        default): from the COG now.
    """

    def __init__(self, forecast, step_length_m: dict[str, Callable[[float], float]],
                 params: LocomotionParameters | None = None,
                 initial_gait: str = "biped", gait_selection: bool = True, speed_adjustment: bool = True,
                 commitment_m: float | None = None, typical_errors: Mapping[str, Sequence[float]] | None = None,
                 transition_cog_m: Mapping[str, float] | None = None):
        self.params = params or LocomotionParameters()
        self.layer = LocomotionLayer(self.params, initial_gait, gait_selection, speed_adjustment)
        if tuple(forecast.gaits) != self.layer.gaits:
            raise ValueError(f"forecast: its gaits {forecast.gaits} are not the layer's {self.layer.gaits}")
        step_length_m = _per_gait("step_length_m", step_length_m, self.layer.gaits, "a step length (a function "
                                  "of the speed)", lambda length: length, callable)
        if commitment_m is not None and not (np.isfinite(commitment_m) and commitment_m > 0):
            raise ValueError(f"commitment_m: a positive distance [m] or None, got {commitment_m!r}")
        self.typical_errors = None if typical_errors is None else _checked_errors(typical_errors, self.layer.gaits)
        self.transition_cog_m = (dict.fromkeys(self.layer.gaits, 0.0) if transition_cog_m is None
                                 else _checked_offsets(transition_cog_m, self.layer.gaits))
        self.columns = tuple(getattr(forecast, "columns", MEASUREMENTS))
        if self.columns not in (MEASUREMENTS, (*MEASUREMENTS, SPEED.column)):
            raise ValueError(f"forecast: reads {list(self.columns)}; the robot gives {list(MEASUREMENTS)}, "
                             f"and {SPEED.column} (its speed) after them")
        self.forecast = forecast
        self.step_length_m = step_length_m
        self.commitment_m = commitment_m
        self._steps = np.arange(self.params.horizon_steps + 1)
        self._last_errors: dict[str, np.ndarray] = {}  # x1..x4 of each gait at its last decision point

    @property
    def gait(self) -> str:
        """The gait in use, as the locomotion layer has it."""
        return self.layer.gait

    def horizon_measurements(self, point: DecisionPoint, extra_steps: int = 0,
                             speed_mps: float | None = None) -> np.ndarray:
        """x1..x6 (and x7) for every gait and step n = 0..N (+ ``extra_steps``) ahead, shape
        (n_gaits, N + 1 + extra, 6 or 7).

        Ahead of the robot, gait a advances by its step length at its speed
        (v_n for the gait in use, v_b for the others) per step; step n reads
        the terrain where it lands, n + 1 step lengths ahead of where the
        COG stands in gait a: where it is now for the gait in use, where a
        change of gait would leave it for the others (:attr:`transition_cog_m`).
        Read from the COG now, the biped looked safe on the flat ground ahead
        of the crawl while a change back would stand it 0.13-0.24 m further
        back, on the cushions just crossed: the robot changed gait back and
        forth, 2-10 times on the paper's course. The errors
        x1..x4 cannot be predicted, so every step keeps the current ones. A
        gait not in use has no errors of its own now. With
        :attr:`typical_errors` it takes its typical errors, each scaled by the
        ratio of the current error of the gait in use to that gait's typical
        one: the ground that doubles the crawl's errors is read as doubling
        the biped's. Without them it takes those it last had when in use (the
        current ones until it has been used). The errors of one gait, measured
        against its own references, say little about another as they are:
        0.08 m of crawl ZMP error read against the biped's x1_max kept the
        biped's risk near 0.7 and the robot crawling on flat ground; a biped
        stumbling against a riser made a learned quadruped's risk 0.26 a step,
        against 0.03 on its typical errors. Read on its typical errors alone,
        the biped looked safe again on the cushions the crawl was crossing, and
        the robot changed gait back and forth (six changes, then a fall).
        With no scan yet, or where the scan does not reach, x5 and x6 are NaN:
        the forecast reads that as the worst case. x7, for a forecast that
        reads it, is the speed of each gait as above.

        Parameters
        ----------
        point : DecisionPoint
            The decision point: the gait in use, its errors x1..x4, the COG x [m] and the laser scan.
        extra_steps : int
            Steps beyond the horizon (for :func:`~robot.locomotion.forecast.committed_risk`).
        speed_mps : float, optional
            The speed of the gait in use [m/s], to forecast it at another than v_n.

        Returns
        -------
        numpy.ndarray
            x1..x6 in m, m, rad, rad/s, rad, m (and x7 in m/s); shape (n_gaits, N + 1 + extra_steps, 6 or 7),
            gaits in the layer's order.
        """
        self._last_errors[point.gait] = np.asarray(point.errors, dtype=float)
        n_steps = len(self._steps) + extra_steps
        return np.stack([self._gait_rows(point, gait, n_steps, self._speed_mps(gait, speed_mps))
                         for gait in self.layer.gaits])

    def _gait_rows(self, point: DecisionPoint, gait: str, n_steps: int, speed_mps: float) -> np.ndarray:
        """One gait's rows of :meth:`horizon_measurements` at ``speed_mps``: (n_steps, 6 or 7)."""
        rows = np.full((n_steps, len(self.columns)), np.nan)
        if gait == point.gait or self.typical_errors is None:
            rows[:, :4] = self._last_errors.get(gait, point.errors)
        else:
            rows[:, :4] = errors_in_other_gait(point.errors, self.typical_errors[point.gait],
                                               self.typical_errors[gait])
        start_m = point.cog_x_m + self.transition_cog_m[gait] - self.transition_cog_m[point.gait]
        positions = start_m + (np.arange(n_steps) + 1) * self.step_length_m[gait](speed_mps)
        if point.scan is not None:
            rows[:, 4], rows[:, 5] = terrain_ahead(point.scan, positions)
        if self.reads_speed:
            rows[:, 6] = speed_reading_mps(gait, speed_mps)
        return rows

    @property
    def reads_speed(self) -> bool:
        """True when the forecast reads x7, the speed: strategy II then weighs each speed by its own risk."""
        return len(self.columns) > len(MEASUREMENTS)

    def commitment_steps(self, speed_mps: float | None = None) -> list[int]:
        """W_a per gait: the steps of gait a, at its speed, that :attr:`commitment_m` of ground holds.

        Parameters
        ----------
        speed_mps : float, optional
            The speed of the gait in use [m/s]; v_n by default.

        Returns
        -------
        list of int
            One per gait, in the layer's order; all 0 without :attr:`commitment_m`.
        """
        if self.commitment_m is None:
            return [0] * len(self.layer.gaits)
        return [window_steps(self.commitment_m, self.step_length_m[gait](self._speed_mps(gait, speed_mps)))
                for gait in self.layer.gaits]

    def risk(self, point: DecisionPoint) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, bool]:
        """The risk the layer decides on (n_gaits, N + 1), that of the gait in use at the other speeds strategy
        II may choose, the measurements of steps n = 0..N, and whether a change of gait fits here.

        Parameters
        ----------
        point : DecisionPoint

        Returns
        -------
        risk : numpy.ndarray
            The forecast's S(k + n, a), or with :attr:`commitment_m` its committed risk.
        speed_risk : numpy.ndarray or None
            For a forecast that reads the speed (:attr:`reads_speed`) and with speed adjustment on: the same
            for the gait in use at v_n - dv and v_n + dv (:meth:`LocomotionLayer.speed_candidates_mps`),
            shape (2, N + 1); else None.
        measurements : numpy.ndarray
            :meth:`horizon_measurements` of steps 0..N.
        fits : bool
            :meth:`change_fits`: False where the other gaits' risk was set to 1.
        """
        windows = self.commitment_steps()
        measurements = self.horizon_measurements(point, max(windows))
        risk = self._committed(self.forecast(measurements), windows)
        fits = self.change_fits(point)
        if not fits:
            risk[np.array(self.layer.gaits) != point.gait] = 1.0
        speed_risk = None
        if self.reads_speed and self.layer.speed_adjustment:
            speed_risk = np.array([self._risk_at(point, speed) for speed in self.layer.speed_candidates_mps()])
        return risk, speed_risk, measurements[:, :len(self._steps)], fits

    def _risk_at(self, point: DecisionPoint, speed_mps: float) -> np.ndarray:
        """The risk of the gait in use over steps 0..N at ``speed_mps`` (committed, with :attr:`commitment_m`):
        its own rows only, read by every gait's CPTs and the row of its own kept."""
        current = self.layer.gaits.index(point.gait)
        windows = self.commitment_steps(speed_mps)
        rows = self._gait_rows(point, point.gait, len(self._steps) + max(windows), speed_mps)
        return self._committed(self.forecast(rows), windows)[current]

    def _committed(self, step_risk: np.ndarray, windows: list[int]) -> np.ndarray:
        """The forecast as the layer decides on it: with :attr:`commitment_m` its committed risk, else itself."""
        return step_risk if self.commitment_m is None else committed_risk(step_risk, windows, len(self._steps))

    def change_fits(self, point: DecisionPoint) -> bool:
        """True when a change of gait may begin here: its ground reads level.

        Its ground runs from the soles, :attr:`transition_cog_m` of the gait in use behind the COG (the
        crawl's soles are back in the transition stance before it stops), to :attr:`commitment_m` ahead of
        the COG. Level: the scan reaches that far and shows no step edge on the way
        (:func:`step_edges_x_m`: a rise of 20 mm or more, which the cushions and the laser's quantisation
        stay under). Always True without :attr:`commitment_m`. The transition is statically
        balanced on level ground only: begun with a step ahead, a shank struck the platform and the hands
        came down on it; begun by the crawl just past a step down, it stood the biped on the platform above
        it. Where a change does not fit, the other gaits' risk reads 1.

        Parameters
        ----------
        point : DecisionPoint

        Returns
        -------
        bool
        """
        if self.commitment_m is None:
            return True
        if point.scan is None:
            return False
        soles_m, end_m = point.cog_x_m - self.transition_cog_m[point.gait], point.cog_x_m + self.commitment_m
        edges_m = step_edges_x_m(point.scan)
        seen = point.scan.hits_m.shape[0] > 0 and point.scan.hits_m[:, 0].max() >= end_m
        return bool(seen and not np.any((edges_m >= soles_m) & (edges_m <= end_m)))

    def _speed_mps(self, gait: str, speed_mps: float | None = None) -> float:
        """The speed [m/s] gait a is forecast at: ``speed_mps`` (v_n by default) for the gait in use, v_b for
        the others."""
        if gait != self.layer.gait:
            return self.layer.basis_speed_mps[gait]
        return self.layer.speed_mps if speed_mps is None else speed_mps

    def decide(self, point: DecisionPoint) -> Decision:
        """One decision point: predict, then update (strategy II) and select (strategy I).

        Parameters
        ----------
        point : DecisionPoint
            The decision point; its gait must be the layer's.

        Returns
        -------
        Decision
            The gait selected and the speed v_n [m/s]; its details hold the readings decided on, the risk now
            and the peak over the horizon, the reward and the basis speed of every gait, and ``change_fits``.

        Raises
        ------
        ValueError
            If the robot's gait is not the layer's.
        """
        if point.gait != self.layer.gait:
            raise ValueError(f"point.gait: the robot is in {point.gait!r} but the layer in {self.layer.gait!r}")
        risk, speed_risk, measurements, fits = self.risk(point)
        self.layer.update(risk, speed_risk)
        selection = self.layer.select()
        now = measurements[self.layer.gaits.index(point.gait), 0]
        details = {
            **{f"decision_{column}": float(v) for column, v in zip(self.columns, now)},
            **{f"risk_{g}": float(risk[i, 0]) for i, g in enumerate(self.layer.gaits)},
            **{f"peak_risk_{g}": float(risk[i].max()) for i, g in enumerate(self.layer.gaits)},
            **{f"reward_{g}": r for g, r in selection.rewards.items()},
            **{f"basis_speed_{g}_mps": v for g, v in self.layer.basis_speed_mps.items()},
            "change_fits": fits,
        }
        return Decision(selection.gait, self.layer.speed_mps, details)


def _per_gait(name: str, values: Mapping, gaits: tuple[str, ...], what: str, convert: Callable,
              valid: Callable) -> dict:
    """``values`` as one converted, valid entry per gait, or a ValueError naming ``name`` and what is wrong.

    ``what`` says what one entry is ("a finite distance [m]"); ``valid`` takes a converted entry.
    """
    missing = set(gaits) - set(values)
    if missing:
        raise ValueError(f"{name}: no value for gait(s) {sorted(missing)}: {what} per gait")
    table = {gait: convert(values[gait]) for gait in gaits}
    bad = {gait: values[gait] for gait in gaits if not valid(table[gait])}
    if bad:
        raise ValueError(f"{name}: {what} per gait, not {bad}")
    return table


def _checked_offsets(offsets: Mapping[str, float], gaits: tuple[str, ...]) -> dict[str, float]:
    """``offsets`` as one finite distance [m] per gait, or a ValueError naming what is wrong."""
    return _per_gait("transition_cog_m", offsets, gaits, "a finite distance [m]", float, np.isfinite)


def _checked_errors(errors: Mapping[str, Sequence[float]], gaits: tuple[str, ...]) -> dict[str, np.ndarray]:
    """``errors`` as one array of four positive finite x1..x4 per gait, or a ValueError naming what is wrong."""
    return _per_gait("typical_errors", errors, gaits, "four positive finite readings x1..x4",
                     lambda row: np.asarray(row, dtype=float),
                     lambda row: row.shape == (4,) and bool((np.isfinite(row) & (row > 0)).all()))
