"""The bundled model and measurement sequence, and the main job that uses them."""

import re

import numpy as np
import pytest

from falling_risk import GaitLimits, InvalidMeasurementError, default_model, load_model, paper_model
from falling_risk.bundled import DEFAULT_MODEL, DEMO_MEASUREMENTS, HANDSET_MODEL
from falling_risk.demo import load_gaits, load_measurements, risk_as_walked, run
from learning.campaign.conditions import CampaignConfig, load_campaign_config
from robot.episode.measurements import limits_with_speed

from script_modules import load_script

COLUMNS = GaitLimits.paper().columns


def test_default_model_is_learned_from_the_bundled_default_campaign_with_its_report():
    model, folder = default_model(), DEFAULT_MODEL.parent
    assert model.cpt_source == "learned from campaign 'default': Z = a fall during the time step k"
    assert model.fall_horizon == "step"  # the risk of one step, as the layer's reward sums it
    assert 0.0 < model.stability_demand < 0.5 and set(model.typical_readings) == set(model.gaits)
    assert CampaignConfig.from_toml(folder / "campaign.toml").values == load_campaign_config("default").values
    assert model.limits == limits_with_speed(paper_model().limits) and model.gaits == paper_model().gaits
    report = (folder / "report.md").read_text()
    pictures = re.findall(r"\]\((calibration_(?:step|H[0-9.]+)\.png)\)", report)
    assert "calibration_step.png" in pictures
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


@pytest.mark.slow  # a DART episode of 30 s
def test_bundled_sequence_is_what_its_script_writes(tmp_path):
    script = load_script("data/measurements/make_demo_walk.py")
    script.main(tmp_path / "walk.csv")
    assert (tmp_path / "walk.csv").read_text() == DEMO_MEASUREMENTS.read_text()


def test_demo_writes_a_plot_and_a_summary(tmp_path):
    summary = run(out_dir=tmp_path)
    assert (tmp_path / "risk.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "summary.txt").read_text().strip() == summary
    assert "biped" in summary and "quadruped" in summary
    assert "gait walked: biped 100 %, quadruped 0 %" in summary
    assert "dropout" not in summary  # the simulated laser saw every step's landing


def test_a_dropout_in_a_sequence_is_read_as_the_worst_case_and_reported(tmp_path):
    lines = DEMO_MEASUREMENTS.read_text().splitlines(keepends=True)
    fields = lines[3].split(",")
    fields[COLUMNS.index("x6") + 1] = ""  # the laser lost the step ahead in the third step
    (tmp_path / "lost.csv").write_text("".join([*lines[:3], ",".join(fields), *lines[4:]]))
    summary = run(HANDSET_MODEL, tmp_path / "lost.csv", tmp_path)
    assert "sensor dropouts: 1 samples (X6), evaluated as worst case" in summary


def test_the_riser_ahead_in_the_demo_sequence_raises_the_handset_biped_risk():
    model = load_model(HANDSET_MODEL)
    _, x = load_measurements(DEMO_MEASUREMENTS, COLUMNS)
    s = model.risk_batch(x)
    before_cushions = np.arange(len(x)) < 4  # the course's first 0.3 m: four steps of 0.08 m
    riser_ahead = x[:, COLUMNS.index("x6")] > 0.03
    assert riser_ahead.sum() >= 5
    assert s[riser_ahead, 0].min() > 0.5 > s[before_cushions, 0].max()
    assert s[:, 1].max() < 0.5


def test_a_gait_not_walked_is_read_on_its_typical_errors_and_the_terrain_ahead(tmp_path):
    model = paper_model()
    model.typical_readings = {"biped": [0.02, 0.005, 0.005, 0.08, 0.0, 0.0],
                              "quadruped": [0.017, 0.006, 0.006, 0.04, 0.0, 0.0]}
    _, x = load_measurements(DEMO_MEASUREMENTS, COLUMNS)
    walked = load_gaits(DEMO_MEASUREMENTS, model.gaits)
    s = risk_as_walked(model, x, walked)
    np.testing.assert_array_equal(s[:, 0], model.risk_batch(x)[:, 0])  # the biped walked: its own readings
    scaled = x[:, :4] * np.array(model.typical_readings["quadruped"][:4]) / model.typical_readings["biped"][:4]
    typical = np.column_stack([scaled, x[:, 4:]])  # as far from its typical errors as the biped from its own
    np.testing.assert_array_equal(s[:, 1], model.risk_batch(typical)[:, 1])
    np.testing.assert_array_equal(risk_as_walked(paper_model(), x, walked), paper_model().risk_batch(x))
    (tmp_path / "crawl.csv").write_text(DEMO_MEASUREMENTS.read_text().replace("biped", "crawl", 1))
    with pytest.raises(InvalidMeasurementError, match="column 'gait' row 0: 'crawl' is not one of the model's gaits"):
        load_gaits(tmp_path / "crawl.csv", model.gaits)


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
