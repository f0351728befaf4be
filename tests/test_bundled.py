"""The bundled model and measurement sequence, and the main job that uses them."""

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from falling_risk import InvalidMeasurementError, default_model, load_model, paper_model
from falling_risk.bundled import DEFAULT_MODEL, HANDSET_MODEL
from falling_risk.demo import DEFAULT_MEASUREMENTS, load_measurements, run
from learning.conditions import CampaignConfig, load_campaign_config

ROOT = Path(__file__).resolve().parent.parent


def test_default_model_is_learned_from_the_bundled_default_campaign_with_its_report():
    model, folder = default_model(), DEFAULT_MODEL.parent
    assert model.cpt_source.startswith("learned from campaign 'default': Z = a fall within")
    assert CampaignConfig.from_toml(folder / "campaign.toml").values == load_campaign_config("default").values
    assert model.limits == paper_model().limits and model.gaits == paper_model().gaits
    report = (folder / "report.md").read_text()
    pictures = re.findall(r"\]\((calibration_H[0-9.]+\.png)\)", report)
    assert pictures
    for picture in pictures:
        assert (folder / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "learned network" in report and "hand-set" in report


def test_bundled_handset_model_is_the_paper_model():
    bundled, built = load_model(HANDSET_MODEL), paper_model()
    assert bundled.cpt_source == "hand-set"
    assert bundled.limits == built.limits
    assert bundled.factor_meanings == built.factor_meanings
    for node in built.network.nodes():
        np.testing.assert_array_equal(bundled.network.get_cpds(node).get_values(),
                                      built.network.get_cpds(node).get_values())


def test_bundled_sequence_is_what_its_script_writes(tmp_path):
    spec = importlib.util.spec_from_file_location("make_demo_walk", ROOT / "data/measurements/make_demo_walk.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.main(tmp_path / "walk.csv")
    assert (tmp_path / "walk.csv").read_text() == DEFAULT_MEASUREMENTS.read_text()


def test_demo_writes_a_plot_and_a_summary(tmp_path):
    summary = run(out_dir=tmp_path)
    assert (tmp_path / "risk.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "summary.txt").read_text().strip() == summary
    assert "biped" in summary and "quadruped" in summary
    assert "sensor dropouts: 10 samples (X6)" in summary


def test_steps_ahead_in_the_demo_sequence_raise_the_handset_biped_risk():
    model = load_model(HANDSET_MODEL)
    time_s, x = load_measurements(DEFAULT_MEASUREMENTS, 6)
    s = model.risk_batch(x, on_missing="worst_case")
    flat, steps = (time_s < 5), (time_s >= 13) & (time_s < 16)
    assert s[steps, 0].min() > 0.5 > s[flat, 0].max()
    assert s[:, 1].max() < 0.5


def test_half_written_sequence_is_rejected(tmp_path):
    text = DEFAULT_MEASUREMENTS.read_text()
    (tmp_path / "cut.csv").write_text(text[: len(text) // 2])
    with pytest.raises(InvalidMeasurementError, match="ends mid-row"):
        load_measurements(tmp_path / "cut.csv", 6)


def test_sequence_with_missing_column_or_bad_time_is_rejected(tmp_path):
    (tmp_path / "a.csv").write_text("time_s,x1,x2\n0,0,0\n")
    with pytest.raises(InvalidMeasurementError, match=r"missing columns \['x3'"):
        load_measurements(tmp_path / "a.csv", 6)
    (tmp_path / "b.csv").write_text("time_s,x1,x2,x3,x4,x5,x6\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n")
    with pytest.raises(InvalidMeasurementError, match="strictly increasing"):
        load_measurements(tmp_path / "b.csv", 6)
