"""The stability demand D of a model of one step's risk, chosen from its own held-out episodes.

Table I's D = 1/2 is the hand-set model's: its S is on the paper's scale,
not a probability. The locomotion layer reads a model of one step's risk
(``fall_horizon="step"``) as its committed risk: the probability of a fall
over the steps the robot cannot leave until a change of gait covers
:data:`~robot.gait.transition.TRANSITION_GROUND_M`
(:func:`robot.locomotion.forecast.committed_risk`). That probability is
calibrated, so D says which probability of a fall there is too high. The
rule here takes D where the committed risk best tells the steps that were
followed by a fall within that window from the steps that were not, on
episodes the model was not fitted to: the threshold of the largest Youden
index J = TPR - FPR, the point of the ROC curve farthest above chance. It
uses the model and its campaign only, never a course.

"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.metrics import roc_curve

from falling_risk.model import FallingRiskModel
from learning.base import InvalidTrainingDataError, falling_risk_of_rows


def committed_windows(rows: pd.DataFrame, risk: np.ndarray) -> pd.DataFrame:
    """Each step's committed risk over the steps its episode then took, and whether a fall came among them.

    Step k commits the robot to the steps k .. k + W, W its
    ``window_steps`` (:func:`learning.campaign.labels.commitment`: the
    ground a change of gait covers, in steps of its gait at its commanded
    speed, as the locomotion layer counts them). Its committed risk is
    1 - prod (1 - S) over the risks those steps were given. A window that the end of an episode cuts short is kept only
    if the episode fell within it; otherwise what would have followed is not
    known (censored).

    Parameters
    ----------
    rows : pandas.DataFrame
        Step rows (:func:`learning.campaign.labels.training_table` at horizon ``"step"``): ``episode``,
        ``time_s``, ``window_steps`` and ``Z``.
    risk : numpy.ndarray
        S of each row's own gait, shape (len(rows),).

    Returns
    -------
    pandas.DataFrame
        One row per kept step: ``committed_risk`` and ``fall_within`` (bool).

    Raises
    ------
    InvalidTrainingDataError
        If ``rows`` lacks a column, or a step's window is not a whole number of steps (NaN: a step at which its
        gait does not advance).
    """
    missing = [c for c in ("episode", "time_s", "window_steps", "Z") if c not in rows.columns]
    if missing:
        raise InvalidTrainingDataError(f"rows: missing column(s) {missing}")
    window = rows["window_steps"].to_numpy(dtype=float)
    if not (np.isfinite(window) & (window >= 0) & (window == np.round(window))).all():
        raise InvalidTrainingDataError("rows: every step's 'window_steps' must be a whole number >= 0 "
                                       "(NaN: its gait did not advance at its commanded speed)")
    table = rows.assign(risk=np.asarray(risk, dtype=float)).sort_values(["episode", "time_s"], kind="stable")
    windows = []
    for _, episode in table.groupby("episode", sort=False):
        survival = np.concatenate([[0.0], np.cumsum(np.log1p(-np.clip(episode["risk"].to_numpy(), 0, 1 - 1e-12)))])
        falls = np.concatenate([[0], np.cumsum(episode["Z"].to_numpy())])
        width = episode["window_steps"].to_numpy(dtype=int)
        start = np.arange(len(episode))
        end = np.minimum(start + width + 1, len(episode))
        fall_within = falls[end] > falls[start]
        kept = (start + width + 1 <= len(episode)) | fall_within
        windows.append(pd.DataFrame({"committed_risk": -np.expm1(survival[end] - survival[start]),
                                     "fall_within": fall_within})[kept])
    return pd.concat(windows, ignore_index=True)


def stability_demand(model: FallingRiskModel, rows: pd.DataFrame) -> float:
    """D for ``model``: the committed risk of the largest Youden index on ``rows`` (see the module docstring).

    Parameters
    ----------
    model : FallingRiskModel
        A model of one step's risk.
    rows : pandas.DataFrame
        Held-out step rows, as :func:`committed_windows` takes them.

    Returns
    -------
    float
        D in (0, 1].

    Raises
    ------
    InvalidTrainingDataError
        If the rows hold no window with a fall, or none without, or no threshold does better than chance.

    Examples
    --------
    Two episodes of six steps, the second with growing errors and a fall in its last step; each step commits
    the robot to the two after it. The first episode ends without a fall, so its last two windows are
    censored:

    >>> from falling_risk import paper_model
    >>> rows = pd.DataFrame({"episode": [0] * 6 + [1] * 6, "time_s": list(range(6)) * 2, "gait": "biped",
    ...                      "window_steps": 2, "Z": [0] * 11 + [1], "X1": [0.0] * 9 + [0.05, 0.1, 0.2],
    ...                      "X2": 0.0, "X3": 0.0, "X4": 0.0, "X5": 0.0, "X6": 0.0})
    >>> windows = committed_windows(rows, falling_risk_of_rows(paper_model(), rows))
    >>> windows.round(3).values.tolist()  # doctest: +NORMALIZE_WHITESPACE
    [[0.067, False], [0.067, False], [0.067, False], [0.067, False], [0.067, False], [0.244, False],
     [0.394, False], [0.515, True], [0.387, True], [0.217, True]]
    >>> round(stability_demand(paper_model(), rows), 3)  # all 3 falls, 2 of 7 others
    0.217
    """
    windows = committed_windows(rows, falling_risk_of_rows(model, rows))
    if windows["fall_within"].nunique() != 2:
        raise InvalidTrainingDataError("rows: the stability demand needs windows with a fall and windows without")
    fpr, tpr, thresholds = roc_curve(windows["fall_within"], windows["committed_risk"])
    best = int(np.argmax(tpr - fpr))
    if tpr[best] - fpr[best] <= 0.0:
        raise InvalidTrainingDataError("rows: the committed risk does not tell the windows with a fall from the "
                                       "others (no threshold with a Youden index above 0)")
    return float(thresholds[best])
