"""The bundled model and measurement sequence, and the main job that uses them."""

import re

import numpy as np
import pytest

from falling_risk import GaitLimits, InvalidMeasurementError, default_model, load_model, paper_model
from falling_risk.bundled import DEFAULT_MODEL, DEMO_MEASUREMENTS, HANDSET_MODEL
from falling_risk.demo import load_measurements, run
from learning.campaign.conditions import CampaignConfig, load_campaign_config

from script_modules import load_script

COLUMNS = GaitLimits.paper().columns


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
    script = load_script("data/measurements/make_demo_walk.py")
    script.main(tmp_path / "walk.csv")
    assert (tmp_path / "walk.csv").read_text() == DEMO_MEASUREMENTS.read_text()


def test_demo_writes_a_plot_and_a_summary(tmp_path):
    summary = run(out_dir=tmp_path)
    assert (tmp_path / "risk.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "summary.txt").read_text().strip() == summary
    assert "biped" in summary and "quadruped" in summary
    assert "sensor dropouts: 10 samples (X6)" in summary


def test_steps_ahead_in_the_demo_sequence_raise_the_handset_biped_risk():
    model = load_model(HANDSET_MODEL)
    time_s, x = load_measurements(DEMO_MEASUREMENTS, COLUMNS)
    s = model.risk_batch(x, on_missing="worst_case")
    flat, steps = (time_s < 5), (time_s >= 13) & (time_s < 16)
    assert s[steps, 0].min() > 0.5 > s[flat, 0].max()
    assert s[:, 1].max() < 0.5


def test_half_written_sequence_is_rejected(tmp_path):
    text = DEMO_MEASUREMENTS.read_text()
    (tmp_path / "cut.csv").write_text(text[: len(text) // 2])
    with pytest.raises(InvalidMeasurementError, match="ends mid-row"):
        load_measurements(tmp_path / "cut.csv", COLUMNS)


@pytest.mark.parametrize("content, message", [
    (b"time_s,x1,x2\n0,0,0\n", r"missing columns \['x3'"),
    (b"time_s,x1,x2,x3,x4,x5,x6\n0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", "strictly increasing"),
    (b"time_s,x1,x2,x3,x4,x5,x6\n0,0,0,zero,0,0,0\n", r"column 'x3' row 0: 'zero' is not a number"),
    (b"time_s,x1\n\xff\xfe,0\n", "not a readable CSV"),
], ids=["missing column", "time not increasing", "not a number", "not UTF-8"])
def test_a_bad_sequence_is_refused_naming_what_is_wrong(tmp_path, content, message):
    (tmp_path / "bad.csv").write_bytes(content)
    with pytest.raises(InvalidMeasurementError, match=message):
        load_measurements(tmp_path / "bad.csv", COLUMNS)
