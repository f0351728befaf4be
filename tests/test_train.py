"""The whole offline pipeline on a tiny campaign: episodes, labels, structure, CPTs, evaluation, model file."""

import io

import numpy as np
import pytest
from tqdm import tqdm

from falling_risk import load_model
from learning import pipeline
from learning.campaign.conditions import CampaignConfig, load_campaign_config
from learning.pipeline import train

pytestmark = pytest.mark.slow  # DART episodes


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("trained")
    bars = []

    def recorded(*args, enabled, **kwargs):  # a bar that counts off a terminal too
        bars.append((enabled, tqdm(*args, file=io.StringIO(), **kwargs)))
        return bars[-1][1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(pipeline, "progress_bar", recorded)
        report = train("tiny_training", out, horizons=("step", 1.0), workers=2, progress=True)
    return out, report, bars


def test_the_progress_bar_counts_every_stage_of_every_horizon(trained):
    *_, bars = trained
    assert [(enabled, bar.total, bar.n) for enabled, bar in bars] == [(True, 2 * len(pipeline.STAGES),
                                                                        2 * len(pipeline.STAGES))]


def test_it_writes_the_model_its_report_and_the_config_it_came_from(trained):
    out, report, _ = trained
    assert report["episodes"] == 12 and set(report["horizons"]) == {"step", "1 s"}
    model = load_model(out / "model")
    assert model.cpt_source == "learned from campaign 'tiny_training': Z = a fall during the time step k"
    risk = model.risk([0.01, 0.005, 0.02, 0.05, 0.0, 0.0])
    assert all(0.0 < s < 1.0 for s in risk.values())
    assert model.fall_horizon == "step"
    assert model.typical_readings is None  # a campaign of the biped alone: what the quadruped reads is not known
    demand = report["horizons"]["step"]["stability demand"]  # a number, or why the validation episodes give none
    assert model.stability_demand == (demand if isinstance(demand, float) else None)
    assert "Stability demand D" in (out / "report.md").read_text()
    assert "the best other" in (out / "report.md").read_text()
    assert "stability demand" not in report["horizons"]["1 s"]  # a model of 1 s is not read as committed
    assert CampaignConfig.from_toml(out / "campaign.toml").values == load_campaign_config("tiny_training").values
    text = (out / "report.md").read_text()
    for model_name in ("learned network", "hand-set", "logistic", "boosting", "threshold"):
        assert model_name in text
    assert (out / "calibration_H1.png").stat().st_size > 1000


def test_every_horizon_is_scored_on_held_out_episodes_only(trained):
    _, report, _ = trained
    for entry in report["horizons"].values():
        assert entry["rows"]["test"] > 0 and entry["falls in test"] > 0
        assert entry["chosen"] in ("Fig. 4", "learned")
    # 12 short episodes: the test episodes' few steps may hold no fall (a step in which a push began is left out)
    assert report["horizons"]["step"]["rows"]["train"] < report["horizons"]["1 s"]["rows"]["train"] / 20
    scores = {row["model"]: row for row in report["horizons"]["1 s"]["scores"]}
    assert np.isfinite(scores["learned network"]["roc_auc"])
    gap = report["horizons"]["1 s"]["roc_auc against the best other"]  # the best of the others, with its interval
    best = max((name for name in scores if name != "learned network"), key=lambda name: scores[name]["roc_auc"])
    assert gap["other"] == best
    assert gap["difference"] == pytest.approx(scores["learned network"]["roc_auc"] - scores[best]["roc_auc"], abs=2e-4)
    assert (gap["interval"].startswith("none (") if isinstance(gap["interval"], str)
            else gap["interval"][0] <= gap["difference"] <= gap["interval"][1])


def test_a_campaign_without_falls_is_refused_by_what_it_lacks(tmp_path):
    quiet = load_campaign_config("tiny").updated({"episodes": 2, "duration_s": 0.5})
    with pytest.raises(ValueError, match="must produce falls"):
        train(quiet, tmp_path, horizons=(1.0,), workers=2)


def test_evaluate_scores_the_model_and_the_baselines_on_every_row_of_the_episodes(trained):
    out, report, _ = trained
    model = load_model(out / "model")
    with_baselines = pipeline.evaluate(model, out / "episodes", trained_dir=out, horizon=1.0)
    assert with_baselines["rows"] == sum(report["horizons"]["1 s"]["rows"].values())  # all of them, not a split
    assert with_baselines["episodes"] == 12 and sum(with_baselines["falls"].values()) > 0
    names = [row["model"] for row in with_baselines["scores"]]
    assert names == ["model", "hand-set", "logistic", "boosting", "threshold"]
    assert with_baselines["roc_auc against the best other"]["other"] in names[1:]
    alone = pipeline.evaluate(model, out / "episodes", horizon=1.0)
    assert [row["model"] for row in alone["scores"]] == ["model", "hand-set"]
    assert alone["scores"][:2] == with_baselines["scores"][:2]  # a fixed model's scores do not depend on the fit


def test_evaluate_needs_the_horizon_of_a_model_that_records_none(trained, model):
    out, *_ = trained
    with pytest.raises(ValueError, match="fall_horizon"):
        pipeline.evaluate(model, out / "episodes")
