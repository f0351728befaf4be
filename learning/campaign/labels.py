"""From simulated episodes to labelled training rows: Z of a time step or a horizon, the table, splits by episode.

Two kinds of label, the *horizon* of a row:

* :data:`STEP` (:func:`step_labels`): one row per time step k of the
  walker, as the locomotion layer decides on it: x1..x4 averaged over the
  step before, x5 and x6 where the step lands, and Z = 1 when the episode
  falls before the next decision point. This is what the reward's S(k + n)
  means (the risk of one step, given its readings), so it is the label of
  the model the layer decides on.
* a time H [s] (:func:`fall_labels`): one row per 20 ms sample, Z = 1 when
  the fall comes within H after it; the horizon of the scores against the
  baselines.

For a horizon H, Z (the fall node) is 1 for a sample when the episode's fall, read off the
physics by :class:`robot.episode.falls.FallDetector`, comes within ``horizon_s``
after it. Which rows are kept follows from what is known about them:

* an episode that fell: every row up to the fall, Z = 1 in the last
  ``horizon_s`` before it;
* an episode that reached the goal: every row, Z = 0 (nothing fell after);
* an episode that ran out of time: Z = 0, but its last ``horizon_s`` are
  dropped, since a fall just after the end would make them 1 (censored);
* a diverged episode (the solver blew up, not the robot) is refused: it says
  nothing about falls.

Rows logged during a transition are dropped too: the locomotion layer
neither estimates nor decides then (the paper's Section VI), so the model
is never asked about them.

The factors Y1..Y3 are labelled from the simulator's privileged ground
truth (:func:`factor_labels`), each against the x_max of the row's gait:

* Y1, internal model error: the true COG strays from the planned one (in
  the frame of the feet as they stand) by more than x2_max, the tracking
  the gait is built to hold;
* Y2, posture: the true torso tilt is off the gait's posture by more than
  x3_max, or the true COG is outside the support polygon;
* Y3, environment beyond the gait's limits: the true step height ahead is
  more than x6_max, the gait's clearance.

:func:`training_table` labels every episode of a campaign into one table
of rows in the network's node names, the table every learner of
:mod:`learning` takes (:mod:`learning.base`).

Training, validation and test sets are split by episode, never by row:
rows 20 ms apart in one episode are nearly the same, and a split by row
would test the model on the episodes it learned from.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from falling_risk.model import STEP  # the horizon of step_labels, and the fall_horizon of its models
from robot.episode.measurements import MEASUREMENTS, SPEED, speed_reading_mps
from robot.episode.observe import MIN_SAMPLES, mean_errors
from robot.gait.switcher import TRANSITION, WALKERS, WALKING
from robot.gait.transition import TRANSITION_GROUND_M
from robot.locomotion.forecast import window_steps

#: Episode outcomes that carry labels (see the module docstring).
LABELLED_OUTCOMES = ("fall", "goal", "timeout")
#: The modes of the episode log in which the locomotion layer reads Falling Risk.
ESTIMATING_MODES = ("walking", "stopping")
SPLITS = ("train", "validation", "test")
#: Ground truth of a time step: its worst value over the step's samples (the factor is present during the step).
_STEP_WORST = {"cog_error_true_m": "max", "tilt_error_true_rad": "max", "support_margin_m": "min",
               "step_height_ahead_true_m": "absmax"}


def fall_labels(log: pd.DataFrame, outcome: str, horizon_s: float) -> pd.DataFrame:
    """The rows of one episode's log that carry a label, with the label Z (0/1) added.

    Parameters
    ----------
    log : pandas.DataFrame
        :attr:`robot.episode.Episode.log`: needs ``time_s``, ``mode`` and
        ``fall``.
    outcome : str
        The episode's outcome (``Episode.summary["outcome"]``).
    horizon_s : float
        H: a sample is labelled 1 when the fall comes at most this long after it.

    Returns
    -------
    pandas.DataFrame
        The kept rows (see the module docstring), renumbered from 0, with the column ``Z`` (int8, 0 or 1).

    Raises
    ------
    ValueError
        For a diverged (or unknown) outcome, a horizon that is not positive
        and finite, missing columns, or a log whose fall flag contradicts
        its outcome.

    Examples
    --------
    >>> import pandas as pd
    >>> log = pd.DataFrame({"time_s": [0.0, 0.5, 1.0, 1.5, 2.0], "mode": "walking",
    ...                     "fall": [False, False, False, False, True]})
    >>> fall_labels(log, "fall", horizon_s=1.0)["Z"].tolist()
    [0, 0, 1, 1, 1]
    >>> fall_labels(log.assign(fall=False), "timeout", horizon_s=1.0)["time_s"].tolist()  # the end is censored
    [0.0, 0.5, 1.0]
    """
    if not (isinstance(horizon_s, (int, float)) and math.isfinite(horizon_s) and horizon_s > 0):
        raise ValueError(f"horizon_s: must be positive and finite, got {horizon_s!r}")
    fall_s = _fall_time_s(log, outcome, ("time_s", "mode", "fall"))
    time_s = log["time_s"].to_numpy(dtype=float)
    if outcome == "fall":
        keep = time_s <= fall_s
        z = (fall_s - time_s <= horizon_s).astype(np.int8)
    else:
        keep = time_s <= time_s[-1] - horizon_s if outcome == "timeout" else np.ones(len(log), dtype=bool)
        z = np.zeros(len(log), dtype=np.int8)
    keep &= log["mode"].isin(ESTIMATING_MODES).to_numpy()
    return log.assign(Z=z)[keep].reset_index(drop=True)


def step_labels(log: pd.DataFrame, outcome: str, unsensed_s=()) -> pd.DataFrame:
    """One row per time step k of one episode's log, as the locomotion layer decided on it, with Z of the step.

    The decision points are rebuilt from the 20 ms log as
    :class:`robot.episode.decide.Decider` meets them: the start of a double
    support (all four limbs down, for the crawl) while walking, once
    :data:`~robot.episode.observe.MIN_SAMPLES` samples have come since the
    last one (a transition drops them). The decider runs every controller
    period, so a decision point here may be up to one control period (20 ms)
    late. Step k's row holds what the layer had at its decision point: x1..x4
    averaged over the samples since the last one (:func:`~robot.episode.observe.mean_errors`),
    and x5, x6 where the step lands, as the latest scan read them. Its Z is
    1 when the episode's fall comes before the next decision point; its
    ground truth is the step's worst (the largest COG and tilt errors and
    step height, the smallest support margin), for :func:`factor_labels`.

    Kept rows: every step of an episode that fell, up to the one it fell in;
    an episode that did not fall loses its last step, cut short by the end
    (censored). A step in which an unannounced push began (a time of
    ``unsensed_s``) is left out: nothing the robot sensed at its decision
    point foretold it, so S(k), the risk the robot can foresee from its
    readings, is not fitted to it.

    Parameters
    ----------
    log : pandas.DataFrame
        :attr:`robot.episode.Episode.log`: needs ``time_s``, ``mode``, ``fall``, ``double_support`` and x1..x6.
    outcome : str
        The episode's outcome.
    unsensed_s : iterable of float
        When [s] something the robot cannot sense began (the campaign's pushes).

    Returns
    -------
    pandas.DataFrame
        One row per kept step: ``time_s`` (its decision point), ``step_end_s`` (the next one, or the end),
        ``gait``, ``speed_cmd_mps`` (the speed commanded at its decision point, where the log has it) and
        ``window_steps`` (the steps after it that a change of gait begun there would cross, :func:`commitment`),
        x1..x6, the step's ground truth where the log has it, ``Z`` (int8), renumbered from 0.

    Raises
    ------
    ValueError
        As :func:`fall_labels`, and for a missing column.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> t = np.round(np.arange(0.0, 4.0, 0.02), 2)
    >>> log = pd.DataFrame({"time_s": t, "mode": "walking", "gait": "biped", "fall": t == 3.98,
    ...                     "double_support": (t % 1.0) < 0.2, **{x: 0.0 for x in MEASUREMENTS}})
    >>> step_labels(log, "fall")[["time_s", "step_end_s", "Z"]].values.tolist()  # the first after 5 samples
    [[0.1, 1.0, 0.0], [1.0, 2.0, 0.0], [2.0, 3.0, 0.0], [3.0, 3.98, 1.0]]
    >>> len(step_labels(log.assign(fall=False), "timeout")), len(step_labels(log, "fall", unsensed_s=[2.5]))
    (3, 3)
    """
    fall_s = _fall_time_s(log, outcome, ("time_s", "mode", "fall", "double_support", "gait", *MEASUREMENTS))
    time_s = log["time_s"].to_numpy(dtype=float)
    mode = log["mode"].to_numpy()
    double_support = log["double_support"].to_numpy(dtype=bool)
    errors = log[list(MEASUREMENTS[:4])].to_numpy(dtype=float)
    decisions, means, first_sample, due = [], [], 0, True
    for i in range(1, len(log)):
        due |= double_support[i] and not double_support[i - 1]
        if mode[i - 1] == TRANSITION:
            first_sample = i  # a transition drops the samples
        if due and mode[i - 1] == WALKING and i - first_sample >= MIN_SAMPLES:
            decisions.append(i)
            means.append(mean_errors(errors[first_sample:i]))
            first_sample, due = i, False
    ends = np.append(time_s[decisions[1:]], time_s[-1]) if decisions else np.empty(0)
    index = np.asarray(decisions, dtype=int)
    rows = pd.DataFrame({"time_s": time_s[index], "step_end_s": ends, "gait": log["gait"].to_numpy()[index]})
    if "speed_cmd_mps" in log.columns:
        rows["speed_cmd_mps"] = log["speed_cmd_mps"].to_numpy(dtype=float)[index]
        rows["window_steps"] = [commitment(gait, speed) for gait, speed in zip(rows["gait"], rows["speed_cmd_mps"])]
    rows[list(MEASUREMENTS[:4])] = np.asarray(means).reshape(len(index), 4)
    rows[list(MEASUREMENTS[4:])] = log[list(MEASUREMENTS[4:])].to_numpy(dtype=float)[index - 1]
    step = np.searchsorted(index, np.arange(len(log)), side="right") - 1  # the step each sample belongs to
    samples = log.assign(step=step)[step >= 0]
    for column, worst in _STEP_WORST.items():
        if column in log.columns:
            values = samples[column].abs() if worst == "absmax" else samples[column]
            grouped = values.groupby(samples["step"])
            rows[column] = (grouped.min() if worst == "min" else grouped.max()).reindex(range(len(index))).to_numpy()
    fell = (rows["time_s"] <= fall_s) & (fall_s < rows["step_end_s"])
    rows["Z"] = (fell | ((rows.index == len(rows) - 1) & (fall_s >= rows["time_s"]))).astype(np.int8)
    keep = np.ones(len(rows), dtype=bool) if outcome == "fall" else rows.index < len(rows) - 1
    for start_s in unsensed_s:
        keep &= ~((rows["time_s"] <= start_s) & (start_s < rows["step_end_s"])).to_numpy()
    if outcome == "fall":
        keep &= (rows["time_s"] <= fall_s).to_numpy()
    return rows[keep].reset_index(drop=True)


def commitment(gait: str, speed_mps: float) -> float:
    """W: the steps of ``gait`` after this one that a change of gait begun now would still cross.

    As the locomotion layer counts them (:meth:`robot.episode.policy.LocomotionPolicy.commitment_steps`):
    :data:`~robot.gait.transition.TRANSITION_GROUND_M` over the gait's step length at ``speed_mps``.

    Parameters
    ----------
    gait : str
        A walker's gait.
    speed_mps : float
        The commanded speed [m/s].

    Returns
    -------
    float
        W, a whole number; NaN for a speed at which the gait does not advance.

    Examples
    --------
    >>> commitment("quadruped", 0.025), commitment("biped", 0.0)
    (12.0, nan)
    """
    length_m = WALKERS[gait].step_length_m(speed_mps)
    return float(window_steps(TRANSITION_GROUND_M, length_m)) if length_m > 0 else math.nan


def _fall_time_s(log: pd.DataFrame, outcome: str, needed) -> float:
    """The time of the episode's fall [s] (inf if it did not fall), after checking the log against its outcome."""
    if outcome not in LABELLED_OUTCOMES:
        raise ValueError(f"outcome: only {LABELLED_OUTCOMES} episodes carry labels, got {outcome!r}")
    missing = [column for column in needed if column not in log.columns]
    if missing:
        raise ValueError(f"log: missing column(s) {missing}")
    falls = log["time_s"][log["fall"].astype(bool)]
    if outcome == "fall" and falls.empty:
        raise ValueError("log: the outcome is a fall but no row is flagged as one")
    if outcome != "fall" and not falls.empty:
        raise ValueError(f"log: a row is flagged as a fall but the outcome is {outcome!r}")
    return float(falls.iloc[0]) if outcome == "fall" else math.inf


def factor_labels(rows: pd.DataFrame, limits) -> pd.DataFrame:
    """``rows`` with Y1..Y3 (0/1) labelled from the privileged ground truth (see the module docstring).

    ``rows`` needs ``gait``, ``cog_error_true_m``, ``tilt_error_true_rad``,
    ``support_margin_m`` (NaN: no limb loaded, not counted as outside) and
    ``step_height_ahead_true_m``; ``limits`` is a
    :class:`falling_risk.limits.GaitLimits` with nodes X2, X3 and X6.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of an episode log with the ground-truth columns above: the COG error [m], the tilt error [rad],
        the support margin [m] and the step height ahead [m].
    limits : GaitLimits
        x_max per gait: x2_max [m], x3_max [rad] and x6_max [m] are the thresholds of Y1, Y2 and Y3.

    Returns
    -------
    pandas.DataFrame
        ``rows`` with the columns ``Y1``, ``Y2`` and ``Y3`` (int8, 0 or 1) added.

    Raises
    ------
    ValueError
        If a ground-truth column is missing.
    """
    needed = ("gait", "cog_error_true_m", "tilt_error_true_rad", "support_margin_m", "step_height_ahead_true_m")
    missing = [c for c in needed if c not in rows.columns]
    if missing:
        raise ValueError(f"rows: missing ground-truth column(s) {missing}")
    x_max = limits.x_max_of(rows["gait"])  # (rows, measured nodes)
    limit = {node: x_max[:, list(limits.nodes).index(node)] for node in ("X2", "X3", "X6")}

    def column(name):
        return rows[name].to_numpy(dtype=float)

    outside = column("support_margin_m") < 0  # False where NaN
    return rows.assign(
        Y1=(column("cog_error_true_m") > limit["X2"]).astype(np.int8),
        Y2=((column("tilt_error_true_rad") > limit["X3"]) | outside).astype(np.int8),
        Y3=(np.abs(column("step_height_ahead_true_m")) > limit["X6"]).astype(np.int8),
    )


def training_table(episodes, limits, horizon, unsensed_s=None) -> tuple[pd.DataFrame, dict]:
    """Labelled rows of every episode, and the fall time of each episode that fell.

    Parameters
    ----------
    episodes : iterable of (episode id, log DataFrame, outcome)
        As :func:`robot.episode.run_episode` gives them; diverged episodes
        are left out.
    limits : GaitLimits
        The log's reading columns (:attr:`~falling_risk.GaitLimits.columns`,
        x1..x6), the table's node names for them, and their x_max. With x7
        (:func:`robot.episode.measurements.limits_with_speed`) it is read off the
        commanded speed of each row (:func:`~robot.episode.measurements.speed_reading_mps`).
    horizon : float or str
        H of the fall label Z [s] (:func:`fall_labels`), or :data:`STEP` (:func:`step_labels`).
    unsensed_s : dict, optional
        Episode -> when [s] its unannounced pushes began, for :data:`STEP` (see :func:`step_labels`).

    Returns
    -------
    rows : pandas.DataFrame
        ``episode``, ``time_s``, ``speed_cmd_mps`` and ``window_steps`` (of step rows, where the logs have the
        speed), the measured nodes (raw readings),
        ``gait``, Y1..Y3 and Z. Rows with a reading missing (the laser sees nothing
        there) are dropped: the fits need every reading.
    fall_times_s : dict
        Episode -> time of its fall [s].
    """
    if horizon != STEP and isinstance(horizon, str):
        raise ValueError(f"horizon: a time [s] or {STEP!r}, got {horizon!r}")
    unsensed_s = unsensed_s or {}
    tables, fall_times_s = [], {}
    for episode, log, outcome in episodes:
        if outcome == "diverged":
            continue
        rows = (step_labels(log, outcome, unsensed_s.get(episode, ())) if horizon == STEP
                else fall_labels(log, outcome, horizon))
        labelled = factor_labels(rows, limits)
        if SPEED.column in limits.columns:
            if "speed_cmd_mps" not in labelled.columns:
                raise ValueError(f"episode {episode}: the log has no speed_cmd_mps, which x7 is read from")
            labelled[SPEED.column] = speed_reading_mps_per_gait(labelled["gait"], labelled["speed_cmd_mps"])
        if outcome == "fall":
            fall_times_s[episode] = float(log.loc[log["fall"].astype(bool), "time_s"].iloc[0])
        renamed = labelled.rename(columns=dict(zip(limits.columns, limits.nodes)))
        speed = ["speed_cmd_mps", "window_steps"] if "window_steps" in renamed.columns else []
        tables.append(renamed[["time_s", *speed, *limits.nodes, "gait", "Y1", "Y2", "Y3", "Z"]].assign(episode=episode))
    rows = pd.concat(tables, ignore_index=True)
    return rows[np.isfinite(rows[list(limits.nodes)]).all(axis=1)].reset_index(drop=True), fall_times_s


def speed_reading_mps_per_gait(gaits: pd.Series, speeds_mps: pd.Series) -> np.ndarray:
    """x7 of rows of several gaits (:func:`~robot.episode.measurements.speed_reading_mps`, gait by gait).

    Parameters
    ----------
    gaits : pandas.Series
        The gait of each row.
    speeds_mps : pandas.Series
        Its commanded speed [m/s].

    Returns
    -------
    numpy.ndarray
        x7 [m/s] per row.

    Examples
    --------
    >>> speed_reading_mps_per_gait(pd.Series(["biped", "quadruped"]), pd.Series([0.1, 0.025])).round(4).tolist()
    [0.06, 0.0125]
    """
    x7 = np.full(len(gaits), np.nan)
    for gait in pd.unique(gaits):
        where = (gaits == gait).to_numpy()
        x7[where] = speed_reading_mps(gait, speeds_mps.to_numpy(dtype=float)[where])
    return x7


def split_by_episode(episodes, fractions=(0.6, 0.2, 0.2), seed: int = 0) -> dict:
    """Assign each episode to one of :data:`SPLITS`, in the given fractions, at random but by ``seed``.

    Parameters
    ----------
    episodes : iterable
        Episode identifiers (their indices or seeds); repeats are one episode.
    fractions : three floats
        Shares of train, validation and test; they must sum to 1. Each set
        gets ``round(share * n)`` episodes, the test set what is left.
    seed : int
        The same seed and the same episodes give the same split.

    Returns
    -------
    dict
        Episode identifier -> ``"train"``, ``"validation"`` or ``"test"``.

    Raises
    ------
    ValueError
        If ``fractions`` is not three non-negative shares summing to 1.

    Examples
    --------
    >>> split = split_by_episode(range(10), seed=1)
    >>> sorted(split.values()).count("test"), len(split)
    (2, 10)
    """
    ids = sorted(set(episodes))
    fractions = tuple(float(f) for f in fractions)
    if len(fractions) != len(SPLITS) or min(fractions) < 0 or not math.isclose(sum(fractions), 1.0):
        raise ValueError(f"fractions: three non-negative shares summing to 1, got {fractions}")
    order = np.random.default_rng(seed).permutation(len(ids))
    n_train = round(fractions[0] * len(ids))
    n_validation = min(round(fractions[1] * len(ids)), len(ids) - n_train)
    names = np.array(["train"] * n_train + ["validation"] * n_validation
                     + ["test"] * (len(ids) - n_train - n_validation))
    return {ids[i]: str(names[rank]) for rank, i in enumerate(order)}
