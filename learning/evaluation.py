"""How well a Falling Risk model predicts falls on held-out episodes: ranking, calibration and warning time.

:func:`classification_scores` gives the scores a rare-event classifier is
judged by (ROC-AUC; average precision, since falls are rare; Brier score;
log loss; the expected calibration error). :func:`lead_time` asks what a
robot would get out of the risk: with an alarm threshold set so that it
raises at most a given number of false alarms per minute of walking, how
long before each fall the alarm comes. :func:`compare` puts both in one
table, one row per model. :func:`roc_auc_difference` says how sure a
difference of two models' ROC-AUC is, with falls few and rows of one
episode alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import sparse  # noqa: E402
from sklearn.calibration import calibration_curve  # noqa: E402
from sklearn.metrics import average_precision_score, brier_score_loss, log_loss, roc_auc_score  # noqa: E402

#: Probabilities are clipped this far from 0 and 1 for the log loss.
EPSILON = 1e-12


def expected_calibration_error(y, p, n_bins: int = 10) -> float:
    """Mean ``|observed fall rate - predicted risk|`` over equal-width risk bins, weighted by their rows.

    Parameters
    ----------
    y : array_like of shape (n_rows,)
        The labels: 1 for a fall, 0 for none.
    p : array_like of shape (n_rows,)
        The predicted risks, probabilities in [0, 1].
    n_bins : int
        The number of bins of width 1 / ``n_bins`` over [0, 1] (a risk of 1 goes into the last).

    Returns
    -------
    float
        The error, a probability in [0, 1]; 0 for a calibrated model.

    Examples
    --------
    >>> expected_calibration_error([0, 0, 1, 1], [0.0, 0.0, 1.0, 1.0])
    0.0
    """
    y, p = np.asarray(y, dtype=float), np.asarray(p, dtype=float)
    bins = np.minimum((p * n_bins).astype(int), n_bins - 1)
    error = 0.0
    for b in np.unique(bins):
        inside = bins == b
        error += inside.sum() * abs(y[inside].mean() - p[inside].mean())
    return float(error / len(y))


def classification_scores(y, p) -> dict[str, float]:
    """ROC-AUC, average precision, Brier score, log loss and expected calibration error of risks ``p``.

    Parameters
    ----------
    y : array_like of shape (n_rows,)
        The labels: 1 for a fall, 0 for none; both must occur.
    p : array_like of shape (n_rows,)
        The predicted risks, finite probabilities in [0, 1] (clipped :data:`EPSILON` from 0 and 1 for the
        log loss).

    Returns
    -------
    dict of str to float
        ``roc_auc``, ``average_precision``, ``brier``, ``log_loss`` (in nats) and ``ece``
        (:func:`expected_calibration_error`, 10 bins).

    Raises
    ------
    ValueError
        If a risk is not a finite probability, or ``y`` holds only one class.
    """
    y, p = np.asarray(y, dtype=int), np.asarray(p, dtype=float)
    if not np.isfinite(p).all() or (p < 0).any() or (p > 1).any():
        raise ValueError("p: risks must be finite probabilities in [0, 1]")
    if len(np.unique(y)) != 2:
        raise ValueError(f"y: needs both falls and non-falls, got only {np.unique(y).tolist()}")
    return {"roc_auc": float(roc_auc_score(y, p)), "average_precision": float(average_precision_score(y, p)),
            "brier": float(brier_score_loss(y, p)), "log_loss": float(log_loss(y, np.clip(p, EPSILON, 1 - EPSILON))),
            "ece": expected_calibration_error(y, p)}


@dataclass(frozen=True)
class Difference:
    """A difference of two scores with its bootstrap interval.

    Parameters
    ----------
    value : float
        The difference on the rows as they are.
    low, high : float
        The interval's bounds: quantiles of the difference over the resamples.
    level : float
        The interval's probability.
    resamples : int
        The resamples it was taken from (those with a fall and a non-fall).
    """

    value: float  #: the difference on the rows as they are
    low: float  #: the interval's lower bound
    high: float  #: the interval's upper bound
    level: float  #: its probability
    resamples: int  #: the resamples with both labels it was taken from


def roc_auc_difference(y, p_a, p_b, groups, level: float = 0.9, n_resamples: int = 2000,
                       seed: int = 0) -> Difference:
    """ROC-AUC of risks ``p_a`` less that of ``p_b``, with a paired bootstrap interval over ``groups``.

    The rows of one episode are alike and a fall ends it, so rows are not
    independent draws: the resamples draw whole groups (episodes) with
    replacement, the same groups for both models (paired), and weigh each
    row by how often its group was drawn. With 63 falls among 2,000 test rows,
    a ROC-AUC is uncertain by about 0.02, as much as the differences the
    report compares.

    Parameters
    ----------
    y : array_like of shape (n_rows,)
        The labels: 1 for a fall, 0 for none; both must occur.
    p_a, p_b : array_like of shape (n_rows,)
        Two models' risks of the same rows.
    groups : array_like of shape (n_rows,)
        The group (episode) of each row.
    level : float
        The interval's probability, in (0, 1).
    n_resamples : int
        Bootstrap resamples; those drawing no fall (or only falls) are left out.
    seed : int
        Of the resampling.

    Returns
    -------
    Difference

    Raises
    ------
    ValueError
        If the arrays differ in length, ``y`` holds one class, ``level`` is not in (0, 1), or fewer than two
        groups hold a fall (or a non-fall).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> episode = np.repeat(np.arange(40), 10)
    >>> y = (rng.random(400) < 0.2).astype(int)
    >>> good, noisy = y + rng.normal(0, 0.5, 400), y + rng.normal(0, 2.0, 400)
    >>> d = roc_auc_difference(y, good, noisy, episode)
    >>> bool(d.low > 0), bool(d.low < d.value < d.high)
    (True, True)
    """
    y, p_a, p_b, groups = (np.asarray(a) for a in (y, p_a, p_b, groups))
    if not len(y) == len(p_a) == len(p_b) == len(groups):
        raise ValueError(f"y, p_a, p_b, groups: need one value per row, got lengths "
                         f"{[len(y), len(p_a), len(p_b), len(groups)]}")
    if len(np.unique(y)) != 2:
        raise ValueError(f"y: needs both falls and non-falls, got only {np.unique(y).tolist()}")
    if not 0 < level < 1:
        raise ValueError(f"level: a probability in (0, 1), got {level!r}")
    names, group = np.unique(groups, return_inverse=True)
    falls = np.bincount(group, weights=y, minlength=len(names))
    others = np.bincount(group, minlength=len(names)) - falls
    if (falls > 0).sum() < 2 or (others > 0).sum() < 2:
        raise ValueError(f"groups: {(falls > 0).sum()} hold a fall and {(others > 0).sum()} a non-fall; resampling "
                         "them needs at least 2 of each")
    drawn = np.random.default_rng(seed).multinomial(len(names), np.full(len(names), 1 / len(names)), n_resamples)
    both = (drawn @ falls > 0) & (drawn @ others > 0)
    differences = _resampled_roc_auc(y, p_a, group, drawn[both]) - _resampled_roc_auc(y, p_b, group, drawn[both])
    low, high = np.quantile(differences, [(1 - level) / 2, (1 + level) / 2])
    return Difference(float(roc_auc_score(y, p_a) - roc_auc_score(y, p_b)), float(low), float(high), level,
                      int(both.sum()))


def _resampled_roc_auc(y: np.ndarray, p: np.ndarray, group: np.ndarray, drawn: np.ndarray,
                       chunk: int = 64) -> np.ndarray:
    """ROC-AUC of ``p`` in each resample, a row of ``drawn`` (how often each group was drawn), ties counted
    half: the Mann-Whitney statistic on the rows weighed by their group's draws, by risk level."""
    levels, level = np.unique(p, return_inverse=True)
    shape = (drawn.shape[1], len(levels))
    falls = sparse.csr_matrix((y.astype(float), (group, level)), shape=shape)  # per group and risk level
    others = sparse.csr_matrix((1.0 - y, (group, level)), shape=shape)
    auc = []
    for start in range(0, len(drawn), chunk):
        weight = drawn[start:start + chunk].astype(float)
        positive, negative = (falls.T @ weight.T).T, (others.T @ weight.T).T
        below = np.cumsum(negative, axis=1) - negative  # non-falls at lower risk levels
        auc.append((positive * (below + negative / 2)).sum(axis=1) / (positive.sum(axis=1) * negative.sum(axis=1)))
    return np.concatenate(auc)


def plot_calibration(curves: dict, path, n_bins: int = 10) -> None:
    """Observed fall rate against predicted risk, one line per model: {name: (y, p)} -> PNG at ``path``.

    Parameters
    ----------
    curves : dict of str to (array_like, array_like)
        Model name -> (labels, 1 for a fall; predicted risks in [0, 1]), one line each.
    path : str or os.PathLike
        The PNG file to write (replaced if it exists).
    n_bins : int
        The number of equal-width risk bins of each curve; empty bins are left out.
    """
    figure, axis = plt.subplots(figsize=(5, 5))
    axis.plot([0, 1], [0, 1], color="grey", linestyle=":", label="perfectly calibrated")
    for name, (y, p) in curves.items():
        observed, predicted = calibration_curve(y, p, n_bins=n_bins, strategy="uniform")
        axis.plot(predicted, observed, marker="o", label=name)
    axis.set(xlabel="predicted risk", ylabel="observed fall rate", xlim=(0, 1), ylim=(0, 1))
    axis.legend(loc="upper left", fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


@dataclass(frozen=True)
class LeadTime:
    """Warning before falls at one alarm threshold.

    Parameters
    ----------
    threshold : float
        The alarm is on while the risk is at least this (``inf``: never).
    false_alarms_per_min : float
        Rises of the alarm that no fall followed within the warning window, per minute of the samples
        outside those windows (NaN when there are none).
    lead_times_s : numpy.ndarray
        Per fall: how long before it the alarm came [s] (0 when it did not).
    """

    threshold: float  #: the alarm is on while the risk is at least this
    false_alarms_per_min: float  #: alarms raised in walking that no fall followed, per minute of it
    lead_times_s: np.ndarray  #: per fall: how long before it the alarm came (0 when it did not)

    @property
    def median_s(self) -> float:
        """The median lead time over the falls [s]; NaN without a fall."""
        return float(np.median(self.lead_times_s)) if len(self.lead_times_s) else math.nan


def lead_time(rows: pd.DataFrame, fall_times_s: dict, false_alarms_per_min: float = 1.0,
              window_s: float = 5.0, n_thresholds: int = 400) -> LeadTime:
    """The lowest alarm threshold with at most ``false_alarms_per_min``, and the warning it gives.

    Parameters
    ----------
    rows : pandas.DataFrame
        ``episode``, ``time_s`` and ``risk`` of every held-out sample.
    fall_times_s : dict
        Episode -> time of its fall [s], for the episodes that fell.
    false_alarms_per_min : float
        The most false alarms per minute of walking outside the warning windows that the threshold may give.
    window_s : float
        An alarm raised within this long before a fall is a warning of it;
        the alarm's first rise in that window sets the lead time. Any other
        rise of the alarm is a false alarm.
    n_thresholds : int
        Thresholds tried: this many quantiles of the risks. The threshold
        taken is the lowest from which on every higher one keeps to the
        false-alarm rate (the rate need not fall steadily: a higher
        threshold can split one alarm in two).

    Returns
    -------
    LeadTime
        The threshold taken, its false-alarm rate, and the lead time of every fall of the episodes in
        ``rows``; the threshold is ``inf`` (no alarm) when even the highest risk gives too many false alarms.
    """
    rows = rows.sort_values(["episode", "time_s"], kind="stable")
    episode = rows["episode"].to_numpy()
    time_s, risk = rows["time_s"].to_numpy(dtype=float), rows["risk"].to_numpy(dtype=float)
    fall_s = rows["episode"].map(fall_times_s).to_numpy(dtype=float)  # NaN where the episode did not fall
    warning = fall_s - time_s <= window_s  # False where NaN
    start = np.r_[True, episode[1:] != episode[:-1]]
    step_s = np.where(start, 0.0, np.diff(time_s, prepend=time_s[0]))
    safe_min = float(step_s[~warning].sum()) / 60.0
    falls = pd.Series(fall_times_s, dtype=float)
    falls = falls[falls.index.isin(set(episode))]

    def at(threshold: float) -> LeadTime:
        alarm = risk >= threshold
        rises = alarm & (start | ~np.r_[False, alarm[:-1]])
        false = int((rises & ~warning).sum())
        first = pd.Series(time_s[warning & alarm]).groupby(episode[warning & alarm]).first()
        leads = (falls - first.reindex(falls.index)).fillna(0.0).to_numpy()
        return LeadTime(float(threshold), false / safe_min if safe_min > 0 else math.nan, leads)

    candidates = np.unique(np.r_[np.quantile(risk, np.linspace(0.0, 1.0, n_thresholds)), np.inf])
    best = at(candidates[-1])
    for threshold in candidates[-2::-1]:  # down from the top while the rate holds
        result = at(threshold)
        if not result.false_alarms_per_min <= false_alarms_per_min:
            break
        best = result
    return best


def compare(risks: dict, test: pd.DataFrame, fall_times_s: dict, false_alarms_per_min: float = 1.0,
            window_s: float = 5.0) -> pd.DataFrame:
    """One row per model: the scores of :func:`classification_scores` and the lead time, on ``test``.

    Parameters
    ----------
    risks : dict of str to ndarray
        Model name -> its risk of every row of ``test``; the table keeps this order.
    test : pandas.DataFrame
        ``episode``, ``time_s`` and ``Z`` of the held-out rows.
    fall_times_s : dict
        Episode -> time of its fall [s], as for :func:`lead_time`.
    false_alarms_per_min, window_s
        Of :func:`lead_time`.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``model``: ``roc_auc``, ``average_precision``, ``brier``,
        ``log_loss``, ``ece``, ``median_lead_time_s`` and ``false_alarms_per_min``.
    """
    table = []
    for name, risk in risks.items():
        warning = lead_time(test.assign(risk=risk), fall_times_s, false_alarms_per_min, window_s)
        table.append({"model": name, **classification_scores(test["Z"], risk),
                      "median_lead_time_s": warning.median_s, "false_alarms_per_min": warning.false_alarms_per_min})
    return pd.DataFrame(table).set_index("model")
