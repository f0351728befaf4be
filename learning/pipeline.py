"""The offline training pipeline: from a campaign config to a model file and its evaluation report.

``falling-risk train CONFIG --out DIR`` calls :func:`train`, which runs (or
resumes) the campaign (:mod:`learning.campaign`) into ``DIR/episodes``,
labels its episodes for each horizon (:func:`learning.campaign.labels.training_table`:
Z of the time step k, or Z within H seconds), splits them by episode,
learns a structure within the core's layers on the training episodes
(:class:`learning.structure.StructureSearch`), fits the CPTs of that
structure (with a latent factor of the commanded speed x7,
:func:`learning.structure.with_speed_factor`) and of the paper's Fig. 4 by
EM on labelled factors (:func:`fit_networks`), keeps the one with the higher held-out likelihood
on the validation episodes, and compares it with the baselines
(:func:`fit_baselines`) on the test episodes
(:func:`learning.evaluation.compare`). The learners are compared through
one mapping, name -> fitted estimator, in the order of the report's rows:
``learned network``, then the baselines ``hand-set``, ``logistic``,
``boosting`` and ``threshold``. It writes

* ``model.bifxml`` and ``model.json``: the model (``falling_risk.load_model``),
  fitted for the first horizon;
* ``report.md`` and ``calibration_*.png``: the scores of every model on the
  test episodes, per horizon;
* ``campaign.toml``: the config the model came from.

``falling-risk evaluate EPISODES`` calls :func:`evaluate`: a trained model,
and the baselines fitted on the training episodes it came from, scored on
the episodes of another campaign (out of distribution: conditions training
never drew).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import tomli_w
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import roc_auc_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from falling_risk import paper_model, save_model
from falling_risk.cli import markdown_table
from falling_risk.model import FallingRiskModel
from falling_risk.network import node_states
from falling_risk.progress import progress as progress_bar
from falling_risk.structure import NetworkStructure
from learning.base import InvalidTrainingDataError, most_probable_states, typical_readings
from learning.baselines import FixedModel, ReadingsClassifier, ThresholdRule
from learning.campaign import limits_with_speed, load_logs, load_manifest, run_campaign
from learning.campaign.conditions import CampaignConfig, load_campaign_config
from learning.campaign.labels import STEP, split_by_episode, training_table
from learning.cpt import CPTEstimator, marginal_pseudo_counts
from learning.demand import stability_demand
from learning.em import SoftEvidenceEM
from learning.evaluation import compare, plot_calibration, roc_auc_difference
from learning.structure import StructureSearch, with_speed_factor

#: Horizons of the label Z: the time step k, or H [s]. The model written is fitted for the first: the risk of
#: one step is what the locomotion layer's reward sums (docs/learning.md, "Labels and splits"); a fall within 1 s
#: is scored for the report, against the figures of the earlier models.
HORIZONS = (STEP, 1.0)
#: The stages of every horizon, as the progress bar counts them.
STAGES = ("labels", "structure", "networks", "baselines", "scores")


def episodes_of(out_dir) -> list:
    """(episode, log, outcome) of every finished, not diverged episode of a campaign directory.

    Parameters
    ----------
    out_dir : str or os.PathLike
        A campaign's output directory (:func:`learning.campaign.run_campaign`).

    Returns
    -------
    list of tuple
        (episode index, its log rows renumbered from 0, its outcome) per episode, in episode order: what
        :func:`learning.campaign.labels.training_table` takes.
    """
    outcomes = load_manifest(out_dir)["outcome"]
    return [(int(e), log.reset_index(drop=True), outcomes[e]) for e, log in load_logs(out_dir).groupby("episode")]


def push_starts_s(out_dir) -> dict:
    """Episode -> when [s] each of its pushes began: what the robot cannot sense coming (``training_table``).

    Parameters
    ----------
    out_dir : str or os.PathLike
        A campaign's output directory.

    Returns
    -------
    dict
        Episode index -> tuple of start times [s], from the manifest's conditions.
    """
    conditions = load_manifest(out_dir)["conditions"]
    return {int(e): tuple(push["start_s"] for push in record["pushes"]) for e, record in conditions.items()}


def start_model(structure: NetworkStructure, train: pd.DataFrame, hand_set: FallingRiskModel,
                limits=None) -> FallingRiskModel:
    """Where EM starts for ``structure``: the hand-set model for Fig. 4's; for another, CPT counts on ``train``
    with every reading read as its most probable state.

    A factor ``train`` does not label (the speed factor) is counted as its first measured parent's most
    probable state: EM keeps the meaning its start gives a latent factor (:mod:`learning.em`).

    Parameters
    ----------
    structure : NetworkStructure
        The structure to fit.
    train : pandas.DataFrame
        The training table, factors labelled.
    hand_set : FallingRiskModel
        The hand-set model: the start for its own structure.
    limits : GaitLimits, optional
        The x_max table of every other structure's measured nodes; the hand-set model's by default.

    Returns
    -------
    FallingRiskModel
        The start model of EM for ``structure``.

    Raises
    ------
    InvalidTrainingDataError
        If a factor has neither a label in ``train`` nor a measured parent.
    """
    if structure == hand_set.structure:
        return hand_set
    limits = limits or hand_set.limits
    states = most_probable_states(train, limits)
    latent = {}
    for factor in (f for f in structure.factors if f not in train.columns):
        measured = [p for p in structure.parents_of(factor) if p in structure.measured]
        if not measured:
            raise InvalidTrainingDataError(f"train: factor {factor} has no label and no measured parent to start "
                                           "it from")
        latent[factor] = states[measured[0]]
    return CPTEstimator(structure, limits, measured="readings").fit(train.assign(**latent)).model_


def fit_networks(train: pd.DataFrame, structures: dict, hand_set: FallingRiskModel, limits=None,
                 max_iterations: int = 50) -> dict[str, SoftEvidenceEM]:
    """Every structure's CPTs fitted by EM on ``train`` (factors labelled), from :func:`start_model`.

    The M-step's prior is :func:`~learning.cpt.marginal_pseudo_counts` of ``train`` (ESS 5): a parent
    configuration the training rows show seldom takes the base rate of a fall, not 1/2.

    Parameters
    ----------
    train : pandas.DataFrame
        The training table.
    structures : dict of str to NetworkStructure
        Name -> structure.
    hand_set : FallingRiskModel
        The hand-set model: the start for its own structure.
    limits : GaitLimits, optional
        The x_max table of the other structures (:func:`start_model`).
    max_iterations : int
        Of :class:`~learning.em.SoftEvidenceEM`.

    Returns
    -------
    dict of str to SoftEvidenceEM
        Name -> the fitted estimator, in the order of ``structures``.
    """
    fitted = {}
    for name, structure in structures.items():
        prior = marginal_pseudo_counts(structure, node_states(structure, hand_set.gaits), train)
        em = SoftEvidenceEM(start_model(structure, train, hand_set, limits), prior="dirichlet", pseudo_counts=prior,
                            max_iterations=max_iterations)
        fitted[name] = em.fit(train)
    return fitted


def fit_baselines(train: pd.DataFrame, hand_set: FallingRiskModel, limits=None) -> dict:
    """The baselines of the report (:mod:`learning.baselines`), fitted on ``train``, in the order of its rows.

    Parameters
    ----------
    train : pandas.DataFrame
        The training table.
    hand_set : FallingRiskModel
        The ``hand-set`` baseline itself, and the sensed readings (x1..x6) of the threshold rule.
    limits : GaitLimits, optional
        The readings of the classifiers, those the learned network takes (x1..x7); the hand-set model's
        by default.

    Returns
    -------
    dict of str to estimator
        ``hand-set``, ``logistic``, ``boosting``, ``threshold``.
    """
    limits = limits or hand_set.limits
    baselines = {
        "hand-set": FixedModel(hand_set),
        "logistic": ReadingsClassifier(make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000)), limits),
        "boosting": ReadingsClassifier(HistGradientBoostingClassifier(random_state=0), limits),
        "threshold": ThresholdRule(hand_set.limits),
    }
    return {name: baseline.fit(train) for name, baseline in baselines.items()}


def train(config, out_dir, horizons=HORIZONS, workers: int | None = None, split_seed: int = 0,
          progress: bool = False) -> dict:
    """Run the pipeline (see the module docstring).

    Parameters
    ----------
    config : CampaignConfig, str or path
        The campaign: a config, a TOML path, or a bundled campaign's name.
    out_dir : str or path
        Where the episodes (``episodes/``, resumed), the model, the report
        and the config go.
    horizons : sequence of float or str
        The label Z's horizons, one report section each: :data:`~learning.campaign.labels.STEP` (a fall during
        the time step k) or H [s] (a fall within H); the model written is fitted for the first.
    workers : int, optional
        Local worker processes of the campaign (default: one per core).
    split_seed : int
        Seed of the split by episode into train, validation and test.
    progress : bool
        Progress bars on a terminal: the campaign's, then one over horizons x :data:`STAGES`.

    Returns
    -------
    dict
        What the report says, as plain data.

    Raises
    ------
    InvalidTrainingDataError
        If the training episodes of a horizon hold no row with a fall, or none without.
    """
    out = Path(out_dir)
    config = config if isinstance(config, CampaignConfig) else load_campaign_config(config)
    run_campaign(config, out / "episodes", workers=workers, progress=progress)
    episodes = episodes_of(out / "episodes")
    pushes = push_starts_s(out / "episodes")
    hand_set = paper_model()
    split = split_by_episode([e for e, _, _ in episodes], seed=split_seed)
    report = {"episodes": len(episodes), "outcomes": pd.Series([o for *_, o in episodes]).value_counts().to_dict(),
              "split": pd.Series(split).value_counts().to_dict(), "horizons": {}}
    chosen = None
    with progress_bar(total=len(horizons) * len(STAGES), desc="training", unit="stage", enabled=progress) as bar:
        for horizon in horizons:
            entry, model = _horizon(episodes, pushes, split, horizon, hand_set, out, bar)
            model.cpt_source = f"learned from campaign {config.name!r}: {label_of(horizon)}"
            model.fall_horizon = horizon
            report["horizons"][_name(horizon)] = entry
            chosen = chosen or model
    save_model(chosen, out / "model")
    (out / "campaign.toml").write_text(tomli_w.dumps(config.to_dict()), encoding="utf-8")
    (out / "report.md").write_text(_markdown(report), encoding="utf-8")
    return report


def evaluate(model: FallingRiskModel, episodes_dir, trained_dir=None, horizon=None, split_seed: int = 0) -> dict:
    """Score ``model`` on the episodes of another campaign, beside the baselines fitted on its training episodes.

    The rows are labelled at the horizon the model was fitted for, as :func:`train` labels them. With
    ``trained_dir`` (the output folder of the :func:`train` run that made the model), the baselines of
    :func:`fit_baselines` are fitted on the training part of its episodes (the same split, by ``split_seed``),
    so that every learner is scored on conditions none of them saw; without it, the hand-set model is the
    only other row.

    Parameters
    ----------
    model : FallingRiskModel
        The model to score.
    episodes_dir : str or os.PathLike
        A campaign's output directory (:func:`learning.campaign.run_campaign`): the episodes to score on.
    trained_dir : str or os.PathLike, optional
        The :func:`train` output folder whose ``episodes/`` the model was trained on.
    horizon : float or str, optional
        The label's horizon; the model's ``fall_horizon`` by default.
    split_seed : int
        Of :func:`train`'s split of ``trained_dir``'s episodes.

    Returns
    -------
    dict
        ``label``, ``episodes``, ``rows``, ``falls`` (rows with Z = 1, per gait) and ``scores`` (one record
        per learner, the columns of :func:`learning.evaluation.compare`).

    Raises
    ------
    ValueError
        If the model has no ``fall_horizon`` and none is given.
    InvalidTrainingDataError
        If the episodes hold no row with a fall, or none without: nothing to score.
    """
    horizon = horizon if horizon is not None else model.fall_horizon
    if horizon is None:
        raise ValueError(f"horizon: the model ({model.cpt_source}) records no fall_horizon; give the horizon "
                         f"its S is the risk of ({STEP!r} or H [s])")
    hand_set = paper_model()
    limits = limits_with_speed(hand_set.limits)
    episodes = episodes_of(episodes_dir)
    rows, fall_times_s = training_table(episodes, limits, horizon, unsensed_s=push_starts_s(episodes_dir))
    if rows["Z"].nunique() != 2:
        raise InvalidTrainingDataError(f"{episodes_dir}: {label_of(horizon)} is {sorted(rows['Z'].unique().tolist())}"
                                       " in every row: nothing to score")
    learners = {"model": FixedModel(model).fit(rows)}  # a fixed model reads nothing of the rows it is fitted on
    if trained_dir is None:
        learners["hand-set"] = FixedModel(hand_set).fit(rows)
    else:
        trained = episodes_of(Path(trained_dir) / "episodes")
        split = split_by_episode([e for e, _, _ in trained], seed=split_seed)
        train_rows, _ = training_table(trained, limits, horizon, unsensed_s=push_starts_s(Path(trained_dir) / "episodes"))
        learners.update(fit_baselines(train_rows[train_rows["episode"].map(split) == "train"], hand_set, limits))
    risks = {name: learner.predict_proba(rows)[:, 1] for name, learner in learners.items()}
    return {"label": label_of(horizon), "episodes": len(episodes), "rows": len(rows),
            "falls": rows.groupby("gait")["Z"].sum().astype(int).to_dict(),
            "scores": compare(risks, rows, fall_times_s).round(4).reset_index().to_dict(orient="records"),
            "roc_auc against the best other": against_best(risks, rows, "model")}


def against_best(risks: dict, rows: pd.DataFrame, name: str) -> dict:
    """ROC-AUC of learner ``name`` less that of the best other, with its 90 % interval over the episodes.

    Parameters
    ----------
    risks : dict of str to numpy.ndarray
        Learner -> its risk of every row.
    rows : pandas.DataFrame
        The scored rows: ``Z`` and ``episode``.
    name : str
        The learner compared, a key of ``risks``.

    Returns
    -------
    dict
        ``other`` (the best other learner by ROC-AUC), ``difference`` and ``interval`` (90 %,
        :func:`learning.evaluation.roc_auc_difference`), rounded to 4 decimals; the interval is the reason
        there is none where fewer than two episodes fell.
    """
    y, groups = rows["Z"].to_numpy(), rows["episode"].to_numpy()
    other = max((o for o in risks if o != name), key=lambda o: roc_auc_score(y, risks[o]))
    try:
        d = roc_auc_difference(y, risks[name], risks[other], groups)
    except ValueError as error:
        difference = roc_auc_score(y, risks[name]) - roc_auc_score(y, risks[other])
        return {"other": other, "difference": round(difference, 4), "interval": f"none ({error})"}
    return {"other": other, "difference": round(d.value, 4), "interval": [round(d.low, 4), round(d.high, 4)]}


def against_best_sentence(gap: dict, name: str) -> str:
    """:func:`against_best`'s result in a sentence, for a report.

    Parameters
    ----------
    gap : dict
        What :func:`against_best` returned.
    name : str
        How the sentence names the learner compared.

    Returns
    -------
    str
    """
    interval = gap["interval"] if isinstance(gap["interval"], str) else "[{:+.4f}, {:+.4f}]".format(*gap["interval"])
    return (f"ROC-AUC of {name} less that of {gap['other']}, the best other: {gap['difference']:+.4f}, "
            f"90 % interval {interval} over the episodes resampled (learning.evaluation.roc_auc_difference).")


def label_of(horizon) -> str:
    """What Z means at ``horizon`` (:data:`~learning.campaign.labels.STEP` or H [s]), in words.

    Parameters
    ----------
    horizon : float or str

    Returns
    -------
    str

    Examples
    --------
    >>> label_of("step"), label_of(1.0)
    ('Z = a fall during the time step k', 'Z = a fall within 1 s')
    """
    return "Z = a fall during the time step k" if horizon == STEP else f"Z = a fall within {horizon:g} s"


def _name(horizon) -> str:
    """The report's key of a horizon: ``step`` or ``H s``."""
    return STEP if horizon == STEP else f"{horizon:g} s"


def _calibration_png(name: str) -> str:
    """The calibration figure of a horizon (by its report key): ``calibration_step.png``, ``calibration_H1.png``."""
    return f"calibration_{STEP}.png" if name == STEP else f"calibration_H{name.removesuffix(' s')}.png"


def _horizon(episodes, pushes: dict, split: dict, horizon, hand_set: FallingRiskModel, out: Path, bar):
    """One horizon's report entry and chosen model; ``bar`` advances by one at the end of every stage."""

    def done(stage: str) -> None:
        bar.set_postfix_str(f"{_name(horizon)}: {stage}", refresh=False)
        bar.update()

    limits = limits_with_speed(hand_set.limits)
    rows, fall_times_s = training_table(episodes, limits, horizon, unsensed_s=pushes)
    part = rows["episode"].map(split)
    train_rows, validation, test = (rows[part == name] for name in ("train", "validation", "test"))
    if train_rows["Z"].nunique() != 2:
        raise InvalidTrainingDataError(
            f"{label_of(horizon)}: the training episodes need rows with Z = 1 and rows with Z = 0, got Z in "
            f"{sorted(train_rows['Z'].unique().tolist())}; the campaign must produce falls (harder terrain, "
            "pushes, more episodes)")
    done("labels")
    learned = with_speed_factor(StructureSearch(hand_set.limits).fit(train_rows).structure_, limits.nodes[-1])
    done("structure")
    networks = fit_networks(train_rows, {"Fig. 4": hand_set.structure, "learned": learned}, hand_set, limits)
    likelihood = {name: network.score(validation) for name, network in networks.items()}
    best = max(likelihood, key=likelihood.get)
    done("networks")
    learners = {"learned network": networks[best], **fit_baselines(train_rows, hand_set, limits)}
    done("baselines")
    entry = {"label": label_of(horizon),
             "rows": {"train": len(train_rows), "validation": len(validation), "test": len(test)},
             "falls in test": int(sum(e in fall_times_s for e in test["episode"].unique())),
             "structure": {name: dict(network.model_.structure.parents) for name, network in networks.items()},
             "validation log-likelihood": {name: round(value, 4) for name, value in likelihood.items()},
             "chosen": best}
    if test["Z"].nunique() == 2:
        risks = {name: learner.predict_proba(test)[:, 1] for name, learner in learners.items()}
        entry["scores"] = compare(risks, test, fall_times_s).round(4).reset_index().to_dict(orient="records")
        entry["roc_auc against the best other"] = against_best(risks, test, "learned network")
        plot_calibration({name: (test["Z"].to_numpy(), risk) for name, risk in risks.items()},
                         out / _calibration_png(_name(horizon)))
    else:
        entry["scores"] = "the test episodes hold no fall (or nothing but falls): nothing to score"
    done("scores")
    model = networks[best].model_
    model.typical_readings = typical_readings(train_rows, model.gaits, model.structure.measured)
    if horizon == STEP:
        entry["stability demand"] = _stability_demand(model, validation)
        model.stability_demand = entry["stability demand"] if isinstance(entry["stability demand"], float) else None
    return entry, model


def _stability_demand(model: FallingRiskModel, validation: pd.DataFrame) -> float | str:
    """D of a model of one step's risk on the validation episodes, or why there is none."""
    try:
        return round(stability_demand(model, validation), 4)
    except InvalidTrainingDataError as error:
        return f"none, Table I's 1/2 stays ({error})"


def _markdown(report: dict) -> str:
    lines = ["# Training report", "",
             f"Episodes: {report['episodes']} ({report['outcomes']}); split by episode: {report['split']}.", ""]
    for name, entry in report["horizons"].items():
        lines += [f"## {entry['label']}", "",
                  f"Rows {entry['rows']}; falls among the test episodes: {entry['falls in test']}.",
                  f"Validation log-likelihood per row: {entry['validation log-likelihood']}; "
                  f"chosen: {entry['chosen']}.",
                  f"Structures: {entry['structure']}.", ""]
        if "stability demand" in entry:
            lines += [f"Stability demand D (learning.demand, on the validation episodes): {entry['stability demand']}.",
                      ""]
        if isinstance(entry["scores"], str):
            lines += [entry["scores"], ""]
        else:
            lines += [markdown_table(entry["scores"]), "",
                      against_best_sentence(entry["roc_auc against the best other"], "the learned network"), "",
                      f"![calibration]({_calibration_png(name)})", ""]
    return "\n".join(lines)
