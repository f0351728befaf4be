"""Online-learning simulation runs: closed-loop course runs one after another, the Falling Risk learning as it goes.

Each run is the paper's closed loop (:func:`robot.episode.closed_loop.run_course`)
on a new seed, its locomotion layer deciding on the model learned so far.
At every decision point the row the layer decided on (x1..x6 of the gait in
use at step n = 0, the gait, the time) joins :class:`DelayedLabels`; its Z
is a fall within that time step k, before the next decision point, so
S(k, a) means what the reward assumes: the risk of that step. Every ``batch_rows`` labelled rows,
:class:`OnlineEM` takes a step and the forecast swaps to the new model
before the next control period; when the run ends (a fall labels its waiting
rows at once) the rest are learned, and the counts are checkpointed.

Every labelled row is scored before it is learned from (prequential: test,
then train), and written to ``stream.parquet``, so that other learners can
be scored on the same stream.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from falling_risk import FallingRiskModel, load_model, save_model
from falling_risk.bundled import HANDSET_MODEL, default_model
from falling_risk.errors import InvalidModelError
from falling_risk.network import node_states
from learning.evaluation import EPSILON, classification_scores
from learning.online.baselines import OnlineLogistic, PgmpyFitUpdate, prequential_risks
from learning.online.checkpoint import load_checkpoint, save_counts, write_whole
from learning.online.em import OnlineEM
from learning.online.labels import DelayedLabels, LabelCounts
from robot.episode.closed_loop import course_config, locomotion_policy
from robot.episode.runner import Episode, run_episode

#: --start -> the model the first run decides on.
START_MODELS = ("learned", "hand-set", "uniform")
#: Per start, how many rows per parent configuration its tables weigh as the prior of :class:`OnlineEM`; None:
#: its own counts (:attr:`~falling_risk.FallingRiskModel.cpt_counts`, the Dirichlet posterior of its training),
#: or 100 rows where it has none. The uniform start knows nothing but which state of each node means "present":
#: at 100 rows a column it would hold every table near 1/2 for hundreds of falls, so it weighs as little as a
#: Laplace prior.
PRIOR_ROWS = {"learned": None, "hand-set": 100.0, "uniform": 2.0}
#: How far the uniform start leans each table towards its factor (or the fall) being present where its parents
#: are: with every table at exactly 1/2, EM cannot tell a factor's two states apart and never moves them.
UNIFORM_TILT = 0.05


def start_model(name: str) -> FallingRiskModel:
    """The model an online run starts from: the bundled learned one, the hand-set one, or a uniform one.

    The uniform model has the hand-set model's structure and x_max; every
    table is 1/2, tilted by :data:`UNIFORM_TILT` per parent in state 1 (for
    the gait, none), so that it knows only which state of each node means
    "present".

    Parameters
    ----------
    name : str
        One of :data:`START_MODELS`.

    Returns
    -------
    FallingRiskModel
    """
    if name == "learned":
        return default_model()
    if name == "hand-set":
        return load_model(HANDSET_MODEL)
    if name != "uniform":
        raise ValueError(f"start: expected one of {START_MODELS}, got {name!r}")
    handset = load_model(HANDSET_MODEL)
    structure = handset.structure
    states = node_states(structure, handset.gaits)
    tables = {}
    for node in (*structure.factors, structure.fall):
        parents = structure.parents_of(node)
        shape = tuple(len(states[parent]) for parent in parents)
        leaning = [i for i, parent in enumerate(parents) if parent != structure.gait]
        present = sum(np.indices(shape)[i] for i in leaning)  # how many of its parents are present (state 1)
        tables[node] = 0.5 + UNIFORM_TILT * (present - len(leaning) / 2)
    return FallingRiskModel.from_tables(structure, handset.limits, tables, cpt_source="uniform")


class OnlineLearningPolicy:
    """A locomotion policy whose Falling Risk learns from the rows it decides on.

    Parameters
    ----------
    policy : robot.episode.policy.LocomotionPolicy
        The closed loop; its forecast is swapped to the learner's model after every step.
    learner : OnlineEM
    labels : DelayedLabels
    batch_rows : int
        Labelled rows per EM step.
    """

    def __init__(self, policy, learner: OnlineEM, labels: DelayedLabels, batch_rows: int = 50):
        self.policy, self.learner, self.labels, self.batch_rows = policy, learner, labels, batch_rows
        self.scored: list[pd.DataFrame] = []  # every labelled row with the risk predicted before learning from it

    def decide(self, point):
        """The layer's decision; the row it was decided on joins the labels, and a step is learned when due.

        Parameters
        ----------
        point : robot.episode.policy.DecisionPoint

        Returns
        -------
        robot.episode.policy.Decision
        """
        decision = self.policy.decide(point)
        self.labels.add(point.time_s, [decision.details[f"decision_{c}"] for c in self.policy.forecast.columns], point.gait)
        self.labels.advance(point.time_s)
        if self.labels.ready >= self.batch_rows:
            self.learn()
        return decision

    def finish(self, episode: Episode) -> None:
        """The run is over: a fall labels the waiting rows at once, any other end drops them; learn the rest.

        Parameters
        ----------
        episode : Episode
            The run, as :func:`robot.episode.runner.run_episode` returned it.
        """
        end_s = float(episode.summary["time_s"])
        if episode.summary["outcome"] == "fall":
            self.labels.fall(end_s)
        else:
            self.labels.end(end_s)
        self.learn()

    def learn(self) -> None:
        """Score the labelled rows under the model now, learn from them, and forecast from the new model."""
        rows = self.labels.take()
        if rows.empty:
            return
        model = self.learner.model
        gait = [model.gaits.index(g) for g in rows["gait"]]
        risk = model.risk_batch(rows[list(model.structure.measured)].to_numpy())[np.arange(len(rows)), gait]
        self.scored.append(rows.assign(risk=risk, batch=len(self.learner.log_likelihood)))
        self.learner.step(rows)
        self.policy.forecast.swap(self.learner.model)


def online_runs(course: str, runs: int, start: str, out, strategy: str = "both", first_seed: int = 1000,
                prior_rows: float | None = None, forgetting: float = 1.0, batch_rows: int = 50,
                duration_s: float = 400.0, risk_quantile: float | None = None) -> pd.DataFrame:
    """Run ``runs`` closed-loop runs of ``course``, learning online; write the results to ``out``.

    After every run it writes, each file whole or not at all (:func:`~learning.online.checkpoint.write_whole`),
    ``stream.parquet`` (every labelled row with its prequential risk), ``runs.csv`` (one row per run) and
    last ``counts.npz``, which records how many runs its counts hold; at the end ``model.bifxml`` and
    ``model.json`` (the final model), ``learning_curve.png`` and ``summary.json``.

    Started again on a folder that holds a checkpoint of the same settings, it goes on after the last run
    the checkpoint counted (the other two files are cut back to it): killed at any moment, it loses only
    the run under way and counts no row twice. A checkpoint of other settings is refused. Asked for fewer
    runs than the checkpoint holds, it runs none and reports all it holds.

    Parameters
    ----------
    course : str
        A bundled course or a course TOML path.
    runs : int
        How many runs.
    first_seed : int
        Run i has seed ``first_seed + i``.
    start : str
        One of :data:`START_MODELS`.
    out : str or os.PathLike
        The folder (made if need be).
    strategy : str
        Of :func:`robot.episode.closed_loop.locomotion_policy`.
    prior_rows : float, optional
        Of :class:`OnlineEM`; :data:`PRIOR_ROWS` of the start by default.
    forgetting : float
        Of :class:`OnlineEM`.
    batch_rows : int
        Labelled rows per EM step.
    duration_s : float
        The longest run [s].
    risk_quantile : float, optional
        Decide on this posterior quantile of S (the model learned so far, under its counts) instead of S.

    Returns
    -------
    pandas.DataFrame
        ``runs.csv``'s rows.

    Raises
    ------
    InvalidModelError
        If ``out`` holds a checkpoint of other settings, or results that fall short of its checkpoint.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    prior_rows = PRIOR_ROWS[start] if prior_rows is None else prior_rows
    settings = {"course": str(course), "start": start, "strategy": strategy, "first_seed": first_seed,
                "prior_rows": prior_rows, "forgetting": forgetting, "batch_rows": batch_rows, "duration_s": duration_s}
    if risk_quantile is not None:  # only then: a checkpoint written before the option still resumes
        settings["risk_quantile"] = risk_quantile
    learner, label_counts, table, stream = _resumed(out, settings)
    learner = learner or OnlineEM(start_model(start), prior_rows=prior_rows, forgetting=forgetting)
    labels = DelayedLabels(learner.counts.structure.measured, learner.counts.gaits, horizon_s=None)
    labels.counts = label_counts
    for run in range(len(table), runs):
        seed = first_seed + run
        layer = locomotion_policy(learner.model, strategy, risk_quantile=risk_quantile)
        policy = OnlineLearningPolicy(layer, learner, labels, batch_rows)
        episode = run_episode(course_config(course, seed=seed, duration_s=duration_s), policy)
        policy.finish(episode)
        scored = pd.concat(policy.scored, ignore_index=True).assign(run=run) if policy.scored else pd.DataFrame()
        stream.append(scored)
        table.append(_run_row(run, seed, episode, scored))
        write_whole(out / "stream.parquet", lambda file: pd.concat(stream, ignore_index=True).to_parquet(file))
        write_whole(out / "runs.csv", lambda file: pd.DataFrame(table).to_csv(file, index=False))
        save_counts(learner.counts, out / "counts", {"settings": settings, "runs_done": len(table),
                                                     "log_likelihood": learner.log_likelihood,
                                                     "labels": asdict(labels.counts)})
    stream = pd.concat(stream, ignore_index=True)
    save_model(learner.model, out / "model")
    runs_table = pd.DataFrame(table)
    plot_learning_curve(runs_table, out / "learning_curve.png", f"{course}, start {start}")
    summary = {"course": course, "start": start, "strategy": strategy, "risk_quantile": risk_quantile,
               "runs": len(runs_table),  # all it holds
               "first_seed": first_seed,
               "prior_rows": prior_rows, "forgetting": forgetting, "batch_rows": batch_rows,
               "horizon": "the time step k: until the next decision point", "falls": int(runs_table["fell"].sum()),
               "labels": asdict(labels.counts), "prequential": prequential_scores(stream, learner.start.limits)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return runs_table


def _resumed(out: Path, settings: dict):
    """The learner, label counts, run rows and stream of the checkpoint in ``out``; (None, LabelCounts(), [], [])
    if none."""
    if not (out / "counts.npz").exists():
        return None, LabelCounts(), [], []
    counts, state = load_checkpoint(out / "counts.npz")
    saved = state.get("settings", {})
    differ = sorted(key for key in settings.keys() | saved.keys() if saved.get(key) != settings.get(key))
    if differ:
        raise InvalidModelError(f"{out}: holds online runs of other settings ({', '.join(differ)}: "
                                f"{[saved.get(k) for k in differ]}, not {[settings.get(k) for k in differ]}); "
                                "choose another folder")
    done = int(state["runs_done"])
    table = pd.read_csv(out / "runs.csv").query("run < @done")
    stream = pd.read_parquet(out / "stream.parquet")
    stream = stream[stream["run"] < done] if "run" in stream else stream
    if len(table) != done:
        raise InvalidModelError(f"{out}: runs.csv holds {len(table)} of the {done} runs counts.npz counted")
    start = start_model(settings["start"])
    learner = OnlineEM.resume(counts, start, state["log_likelihood"])
    return learner, LabelCounts(**state["labels"]), table.to_dict(orient="records"), [stream]


def prequential_scores(stream: pd.DataFrame, limits) -> dict:
    """Log loss, ROC-AUC and ECE over the stream: of the online learner, and of the baselines on its batches.

    Parameters
    ----------
    stream : pandas.DataFrame
        ``stream.parquet``'s rows: readings, ``gait``, ``Z``, ``risk`` (the online learner's) and ``batch``.
    limits : GaitLimits
        The measured nodes and x_max the baselines read.

    Returns
    -------
    dict
        Learner -> its scores (ROC-AUC and ECE where both labels occur); empty for an empty stream.
    """
    if stream.empty:
        return {}
    scores = {"online EM": _scores(stream)}
    for name, baseline in (("pgmpy fit_update", PgmpyFitUpdate(limits)), ("online logistic", OnlineLogistic(limits))):
        scores[name] = _scores(stream.assign(risk=prequential_risks(stream, baseline)))
    return scores


def _run_row(run: int, seed: int, episode: Episode, scored: pd.DataFrame) -> dict:
    s = episode.summary
    return {"run": run, "seed": seed, "outcome": s["outcome"], "fell": int(s["outcome"] == "fall"),
            "time_s": s["time_s"], "distance_m": s["distance_m"],
            "transitions": " ".join(f"{to}@{x:.2f}m" for to, x in episode.transition_starts_m()),
            "rows": len(scored), "fall_rows": int(scored["Z"].sum()) if len(scored) else 0,
            **{f"prequential_{k}": v for k, v in _scores(scored).items()}}


def _scores(scored: pd.DataFrame) -> dict:
    """Log loss of the rows' prequential risks, and ROC-AUC and ECE where both labels occur."""
    if scored.empty:
        return {}
    y, p = scored["Z"].to_numpy(), scored["risk"].to_numpy()
    if len(np.unique(y)) < 2:  # classification_scores needs both labels
        return {"log_loss": float(-np.mean(np.log(np.clip(np.where(y == 1, p, 1 - p), EPSILON, None))))}
    scores = classification_scores(y, p)
    return {key: scores[key] for key in ("log_loss", "roc_auc", "ece")}


def plot_learning_curve(runs: pd.DataFrame, path, title: str) -> None:
    """Falls (cumulative), travel time and prequential log loss per run, to a PNG.

    Parameters
    ----------
    runs : pandas.DataFrame
        ``runs.csv``'s rows.
    path : str or os.PathLike
        The PNG.
    title : str
        Above the first panel.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    axes[0].step(runs["run"], runs["fell"].cumsum(), where="post")
    axes[0].set_ylabel("falls so far")
    goals = runs["outcome"] == "goal"
    axes[1].plot(runs.loc[goals, "run"], runs.loc[goals, "time_s"], "o")
    axes[1].plot(runs.loc[~goals, "run"], runs.loc[~goals, "time_s"], "x", color="tab:red")
    axes[1].set_ylabel("time [s] (x: not at the goal)")
    if "prequential_log_loss" in runs:
        axes[2].plot(runs["run"], runs["prequential_log_loss"], "o-")
    axes[2].set_ylabel("prequential log loss")
    axes[2].set_xlabel("run")
    axes[0].set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
