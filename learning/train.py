"""The offline training pipeline: from a campaign config to a model file and its evaluation report.

``python -m learning.train CONFIG --out DIR`` runs (or resumes) the
campaign (:mod:`learning.campaign`) into ``DIR/episodes``, labels its
episodes for each horizon H (:mod:`learning.labels`), splits them by
episode, learns a structure within the core's layers on the training
episodes (:mod:`learning.structure`), fits the CPTs of that structure and
of the paper's Fig. 4 by EM on labelled factors (:mod:`learning.em`), keeps
the one with the higher held-out likelihood on the validation episodes, and
compares it with the baselines on the test episodes
(:mod:`learning.training`). It writes

* ``model.xmlbif`` and ``model.json``: the model (``falling_risk.load_model``),
  fitted for the first horizon;
* ``report.md`` and ``calibration_H*.png``: the scores of every model on the
  test episodes, per horizon;
* ``campaign.toml``: the config the model came from.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd
import tomli_w

from falling_risk import paper_model
from falling_risk.model import FallingRiskModel
from learning.campaign import load_logs, load_manifest, run_campaign
from learning.conditions import CampaignConfig, load_campaign_config
from learning.evaluation import plot_calibration
from learning.labels import split_by_episode
from learning.parameters import CPTEstimator
from learning.structure import held_out_log_likelihood, learn_structure, most_probable_states
from learning.training import compare, fit_models, training_table


#: Horizons H of the label Z [s]. The model written is fitted for the first: 5 s of warning is what the
#: locomotion layer needs (docs/learning.md, "The shipped model"); 1 s and 0.5 s are scored for the report.
HORIZONS_S = (5.0, 1.0, 0.5)


def episodes_of(out_dir) -> list:
    """(episode, log, outcome) of every finished, not diverged episode of a campaign directory."""
    outcomes = load_manifest(out_dir)["outcome"]
    return [(int(e), log.reset_index(drop=True), outcomes[e]) for e, log in load_logs(out_dir).groupby("episode")]


def _start_model(structure, train: pd.DataFrame, hand_set: FallingRiskModel) -> FallingRiskModel:
    """The hand-set model for Fig. 4's structure; for another, counts on the readings' most probable states."""
    if structure == hand_set.structure:
        return hand_set
    complete = most_probable_states(train, hand_set.limits)
    return CPTEstimator(structure, hand_set.gaits).fit(complete).to_model(hand_set.limits)


def train(config, out_dir, horizons_s=HORIZONS_S, workers: int | None = None, split_seed: int = 0) -> dict:
    """Run the pipeline (see the module docstring); returns what the report says, as plain data."""
    out = Path(out_dir)
    config = config if isinstance(config, CampaignConfig) else load_campaign_config(config)
    run_campaign(config, out / "episodes", workers=workers)
    episodes = episodes_of(out / "episodes")
    hand_set = paper_model()
    split = split_by_episode([e for e, _, _ in episodes], seed=split_seed)
    report = {"episodes": len(episodes), "outcomes": pd.Series([o for *_, o in episodes]).value_counts().to_dict(),
              "split": pd.Series(split).value_counts().to_dict(), "horizons": {}}
    chosen = None
    for horizon_s in horizons_s:
        rows, fall_times_s = training_table(episodes, hand_set.limits, horizon_s)
        part = rows["episode"].map(split)
        train_rows, validation, test = (rows[part == name] for name in ("train", "validation", "test"))
        if train_rows["Z"].nunique() != 2:
            raise ValueError(f"H = {horizon_s:g} s: the training episodes need rows with and without a fall "
                             f"within H, got Z in {sorted(train_rows['Z'].unique().tolist())}; the campaign must "
                             "produce falls (harder terrain, pushes, more episodes)")
        learned_structure = learn_structure(train_rows, hand_set.limits)
        candidates = {}  # name -> (model, predictors, validation log-likelihood)
        for name, structure in (("Fig. 4", hand_set.structure), ("learned", learned_structure)):
            model, models = fit_models(train_rows, _start_model(structure, train_rows, hand_set), hand_set)
            candidates[name] = (model, models, held_out_log_likelihood(model, validation))
        best = max(candidates, key=lambda name: candidates[name][2])
        model, models, _ = candidates[best]
        model.cpt_source = f"learned from campaign {config.name!r}: Z = a fall within {horizon_s:g} s"
        entry = {"rows": {"train": len(train_rows), "validation": len(validation), "test": len(test)},
                 "falls in test": int(sum(e in fall_times_s for e in test["episode"].unique())),
                 "structure": {name: dict(c[0].structure.parents) for name, c in candidates.items()},
                 "validation log-likelihood": {name: round(c[2], 4) for name, c in candidates.items()},
                 "chosen": best}
        if test["Z"].nunique() == 2:
            scores = compare(models, test, fall_times_s)
            entry["scores"] = scores.round(4).reset_index().to_dict(orient="records")
            plot_calibration({name: (test["Z"].to_numpy(), predict(test)) for name, predict in models.items()},
                             out / f"calibration_H{horizon_s:g}.png")
        else:
            entry["scores"] = "the test episodes hold no fall (or nothing but falls): nothing to score"
        report["horizons"][f"{horizon_s:g} s"] = entry
        chosen = chosen or model
    chosen.save(out / "model")
    (out / "campaign.toml").write_text(tomli_w.dumps(config.to_dict()), encoding="utf-8")
    (out / "report.md").write_text(_markdown(report), encoding="utf-8")
    return report


def _markdown(report: dict) -> str:
    lines = ["# Training report", "", f"Episodes: {report['episodes']} ({report['outcomes']}); "
             f"split by episode: {report['split']}.", ""]
    for horizon, entry in report["horizons"].items():
        lines += [f"## Z = a fall within {horizon}", "",
                  f"Rows {entry['rows']}; falls among the test episodes: {entry['falls in test']}.",
                  f"Validation log-likelihood per row: {entry['validation log-likelihood']}; chosen: {entry['chosen']}.",
                  f"Structures: {entry['structure']}.", ""]
        if isinstance(entry["scores"], str):
            lines += [entry["scores"], ""]
        else:
            lines += [_table(entry["scores"]), "",
                      f"![calibration](calibration_H{horizon.removesuffix(' s')}.png)", ""]
    return "\n".join(lines)


def _table(records: list[dict]) -> str:
    """A Markdown table of rows of equal keys."""
    keys = list(records[0])
    return "\n".join(["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
                     + ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in records])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", help="campaign TOML path, or a bundled campaign's name (tiny, default)")
    parser.add_argument("--out", required=True, help="output directory (its episodes/ resumes)")
    parser.add_argument("--horizons", type=float, nargs="+", default=list(HORIZONS_S),
                        help="H of the label Z [s]; the model written is fitted for the first")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    report = train(args.config, args.out, tuple(args.horizons), args.workers)
    print(json.dumps({"out": args.out, "episodes": report["episodes"],
                      "chosen": {h: e["chosen"] for h, e in report["horizons"].items()}}))


if __name__ == "__main__":
    main()
