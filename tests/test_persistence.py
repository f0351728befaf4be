"""Saving and loading: exact round trips, standard files, atomic writes, resealing, clear errors."""

import json
import os
import warnings

import numpy as np
import pytest
from model_files import edit_metadata, rounded_network_text, saved, set_network_hash, with_cpt
from pgmpy.readwrite import BIFReader, XMLBIFReader, XMLBIFWriter
from random_models import random_measurements, random_model

from falling_risk import (
    InvalidModelError,
    RoundedTableWarning,
    load_model,
    paper_model,
    persistence,
    reseal_model,
    save_model,
)
from falling_risk.handset import noisy_or


def _same_cpts(a, b):
    for node in a.nodes():
        ca, cb = a.get_cpds(node), b.get_cpds(node)
        assert ca.variables == cb.variables
        assert {k: [str(s) for s in v] for k, v in ca.state_names.items()} == cb.state_names
        np.testing.assert_array_equal(ca.get_values(), cb.get_values())


@pytest.mark.parametrize("format", ["xmlbif", "bif"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_round_trip_is_exact(tmp_path, format, seed):
    model = random_model(seed)
    loaded = load_model(save_model(model, tmp_path / "m", format=format))
    _same_cpts(model.network, loaded.network)
    assert loaded.structure == model.structure
    assert loaded.limits == model.limits
    assert loaded.cpt_source == model.cpt_source
    x = random_measurements(seed, model, 50)
    np.testing.assert_array_equal(loaded.risk_batch(x), model.risk_batch(x))


@pytest.mark.parametrize("format, name, reader", [("xmlbif", "m.bifxml", XMLBIFReader), ("bif", "m.bif", BIFReader)])
def test_network_file_reads_back_with_pgmpy_alone(tmp_path, format, name, reader):
    model = paper_model()
    save_model(model, tmp_path / "m", format=format)
    network = reader(path=str(tmp_path / name)).get_model()
    assert network.check_model()
    _same_cpts(model.network, network)


def test_metadata_records_units_limits_meanings_and_version(tmp_path):
    meta = json.loads(save_model(paper_model(), tmp_path / "m").read_text())
    assert meta["format_version"] == persistence.FORMAT_VERSION
    assert (meta["network_file"], meta["network_format"]) == ("m.bifxml", "xmlbif")
    assert meta["cpt_source"] == "hand-set"
    assert meta["measurements"][0]["unit"] == "m" and meta["measurements"][3]["unit"] == "rad/s"
    assert meta["measurements"][0]["x_max"] == {"biped": 0.05, "quadruped": 0.076}
    assert "internal model error" in meta["factor_meanings"]["Y1"]


def test_load_accepts_any_of_the_two_paths(tmp_path):
    save_model(paper_model(), tmp_path / "m")
    for path in ("m", "m.json", "m.bifxml", str(tmp_path / "m")):
        assert load_model(tmp_path / path).gaits == ("biped", "quadruped")


def test_a_dot_in_the_name_is_kept(tmp_path):
    meta = save_model(paper_model(), tmp_path / "run.2")
    assert meta.name == "run.2.json" and (tmp_path / "run.2.bifxml").is_file()
    assert load_model(tmp_path / "run.2").cpt_source == "hand-set"


def test_xmlbif_files_of_earlier_versions_still_load(tmp_path):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    network.rename(tmp_path / "m.xmlbif")
    edit_metadata(meta, lambda data: data.update(network_file="m.xmlbif"))
    x = random_measurements(0, model, 20)
    np.testing.assert_array_equal(load_model(tmp_path / "m.xmlbif").risk_batch(x), model.risk_batch(x))


def test_truncated_network_file_is_detected(tmp_path):
    network, _ = saved(tmp_path)
    network.write_text(network.read_text()[:500])
    with pytest.raises(InvalidModelError, match="does not match the SHA-256.*reseal_model"):
        load_model(tmp_path / "m")


def test_malformed_network_file_is_named(tmp_path):
    network, meta = saved(tmp_path)
    network.write_text(network.read_text()[:500])
    set_network_hash(network, meta)
    with pytest.raises(InvalidModelError, match=r"m\.bifxml: not a readable xmlbif network"):
        load_model(tmp_path / "m")


def test_corrupt_metadata_is_named(tmp_path):
    _, meta = saved(tmp_path)
    meta.write_text(meta.read_text()[:40])
    with pytest.raises(InvalidModelError, match=r"m\.json: not valid JSON"):
        load_model(tmp_path / "m")


def _set(key, value):
    return lambda data: data.update({key: value})


def _drop_fall_role(data):
    del data["roles"]["fall"]


def _negative_x_max(data):
    data["measurements"][1]["x_max"]["biped"] = -1.0


@pytest.mark.parametrize(
    "edit, message",
    [
        (_set("format_version", 0), "unknown 'format_version' 0"),
        (_set("format_version", 2), "unknown 'format_version' 2"),
        (_set("format_version", "1"), "'format_version' must be an integer, got the string \"1\""),
        (_drop_fall_role, "missing key 'roles.fall'"),
        (_negative_x_max, r"'measurements\[1\]\.x_max\.biped' must be positive and finite"),
        (_set("network_format", "xdsl"), "'network_format' must be one of \\['xmlbif', 'bif'\\], got the string \"xdsl\""),
        (_set("network_file", "m.bif"), "'network_file' must be a plain file name .* ending in .bifxml or .xmlbif"),
        (_set("colour", "red"), "unknown key 'colour'"),
        (_set("fall_horizon", "5 s"), "'fall_horizon' must be \"step\", a positive number of seconds or null"),
        (_set("fall_horizon", -1.0), "'fall_horizon' must be"),
    ],
)
def test_bad_metadata_is_named(tmp_path, edit, message):
    _, meta = saved(tmp_path)
    edit_metadata(meta, edit)
    with pytest.raises(InvalidModelError, match=message):
        load_model(tmp_path / "m")


def test_missing_files_are_named(tmp_path):
    with pytest.raises(InvalidModelError, match="metadata file not found"):
        load_model(tmp_path / "nothing")
    network, _ = saved(tmp_path)
    network.unlink()
    with pytest.raises(InvalidModelError, match="network file not found"):
        load_model(tmp_path / "m")


def test_interrupted_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    network, meta = saved(tmp_path)
    before = network.read_text(), meta.read_text()

    def crash(*_):
        raise KeyboardInterrupt  # the process is stopped mid-write

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(KeyboardInterrupt):
        save_model(random_model(5), tmp_path / "m")
    assert (network.read_text(), meta.read_text()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.bifxml", "m.json"]  # no temp file left
    load_model(tmp_path / "m")


def test_interruption_between_the_two_files_is_detected_not_mixed(tmp_path, monkeypatch):
    saved(tmp_path)
    real_replace, calls = os.replace, []

    def replace_then_die(src, dst):
        calls.append(dst)
        if len(calls) == 2:  # the metadata, written last
            raise KeyboardInterrupt
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace_then_die)
    with pytest.raises(KeyboardInterrupt):
        save_model(random_model(5), tmp_path / "m")
    monkeypatch.setattr(os, "replace", real_replace)
    with pytest.raises(InvalidModelError, match="interrupted"):
        load_model(tmp_path / "m")


def test_unknown_save_format_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="format"):
        save_model(paper_model(), tmp_path / "m", format="xdsl")


def test_saved_files_are_readable_by_others(tmp_path):
    save_model(paper_model(), tmp_path / "m")
    assert (tmp_path / "m.bifxml").stat().st_mode & 0o044 == 0o044


def _edit_z_table(network_path, model, links, leak):
    """Rewrite the network file as another tool would: Z's biped table replaced by a noisy-OR."""
    values = model.network.get_cpds("Z").get_values().copy()
    p = values[1].reshape(2, 2, 2, 2)
    p[..., 0] = noisy_or(links, leak)
    values = np.stack([1 - p.ravel(), p.ravel()])
    network_path.write_text(str(XMLBIFWriter(with_cpt(model.network, "Z", values))))


def test_reseal_accepts_an_edit_made_in_another_tool(tmp_path):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    _edit_z_table(network, model, (0.4, 0.5, 0.8), leak=0.05)
    with pytest.raises(InvalidModelError, match="reseal_model"):
        load_model(tmp_path / "m")
    assert reseal_model(tmp_path / "m") == meta
    edited = load_model(tmp_path / "m")
    leaks = np.array([0.01, 0.01, 0.005])  # Pr(Y_i = 1) with every reading 0
    expected = 1 - 0.95 * np.prod(1 - np.array([0.4, 0.5, 0.8]) * leaks)
    assert edited.risk([0.0] * 6)["biped"] == pytest.approx(expected, rel=0, abs=1e-15)
    assert edited.limits == model.limits and edited.cpt_source == model.cpt_source
    assert oct(meta.stat().st_mode & 0o777) == oct(0o644)


def test_reseal_refuses_an_edit_that_is_not_a_model_and_leaves_the_metadata(tmp_path):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    before = meta.read_text()
    values = model.network.get_cpds("Y1").get_values().copy()
    values[1, 0] += 0.01
    network.write_text(str(XMLBIFWriter(with_cpt(model.network, "Y1", values))))
    with pytest.raises(InvalidModelError, match=r"CPT of 'Y1': column 0 .* sums to 1.01"):
        reseal_model(tmp_path / "m")
    assert meta.read_text() == before


def test_reseal_is_atomic(tmp_path, monkeypatch):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    _edit_z_table(network, model, (0.4, 0.5, 0.8), leak=0.05)
    before = meta.read_text()
    monkeypatch.setattr(os, "fsync", lambda _: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        reseal_model(tmp_path / "m")
    assert meta.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.bifxml", "m.json"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tables_rounded_to_6_digits_are_renormalised_with_a_warning(tmp_path, seed):
    model = random_model(seed)
    network, _ = saved(tmp_path, model)
    network.write_text(rounded_network_text(model.network))
    _reseal_quietly(tmp_path / "m")
    with pytest.warns(RoundedTableWarning, match=r"m\.bifxml: CPT of '\w+' has a column summing to 1 only within"):
        loaded = load_model(tmp_path / "m")
    x = random_measurements(seed, model, 200)
    assert np.abs(loaded.risk_batch(x) - model.risk_batch(x)).max() <= 1e-6
    sums = [loaded.network.get_cpds(n).get_values().sum(axis=0) for n in loaded.network.nodes()]
    assert max(np.abs(s - 1).max() for s in sums) <= 1e-15
    save_model(loaded, tmp_path / "again")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # saved again at full precision: nothing left to renormalise
        load_model(tmp_path / "again")


def _reseal_quietly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RoundedTableWarning)
        reseal_model(path)


def test_a_column_off_by_more_than_rounding_is_refused(tmp_path):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    values = model.network.get_cpds("Y3").get_values().copy()
    values[1, 3] += 2e-6  # a binary column rounded to 6 digits is within 1e-6
    network.write_text(str(XMLBIFWriter(with_cpt(model.network, "Y3", values))))
    set_network_hash(network, meta)
    with pytest.raises(InvalidModelError, match=r"CPT of 'Y3': column 3 \(X5=1, X6=1\) sums to 1.0000019"):
        load_model(tmp_path / "m")


@pytest.mark.parametrize("node", ["X2", "gait"])
def test_a_stored_non_uniform_prior_is_refused_on_load(tmp_path, node):
    model = paper_model()
    network, meta = saved(tmp_path, model)
    network.write_text(str(XMLBIFWriter(with_cpt(model.network, node, [[0.3], [0.7]]))))
    set_network_hash(network, meta)
    with pytest.raises(InvalidModelError, match=f"CPT of '{node}': the stored prior .* is not uniform"):
        load_model(tmp_path / "m")


def test_the_stability_demand_reads_back_and_older_files_have_none(tmp_path):
    model = paper_model()
    model.stability_demand = 0.12
    save_model(model, tmp_path / "m")
    assert load_model(tmp_path / "m").stability_demand == 0.12
    edit_metadata(tmp_path / "m.json", lambda data: data.pop("stability_demand"))  # as written before 2026-12-24
    assert load_model(tmp_path / "m").stability_demand is None
    for bad in (0.0, 1.5, "0.1", True):
        edit_metadata(tmp_path / "m.json", _set("stability_demand", bad))
        with pytest.raises(InvalidModelError, match="'stability_demand' must be a number in \\(0, 1\\] or null"):
            load_model(tmp_path / "m")
    with pytest.raises(InvalidModelError, match="stability_demand"):
        type(model)(model.network, model.structure, model.limits, cpt_source="x", stability_demand=0.0)


@pytest.mark.parametrize("fall_horizon", ["step", 1.0, None])
def test_what_s_is_the_probability_of_reads_back_and_older_files_have_none(tmp_path, fall_horizon):
    model = paper_model()
    model.fall_horizon = fall_horizon
    save_model(model, tmp_path / "m")
    assert load_model(tmp_path / "m").fall_horizon == fall_horizon
    edit_metadata(tmp_path / "m.json", lambda data: data.pop("fall_horizon"))  # as written before 2026-12-24
    assert load_model(tmp_path / "m").fall_horizon is None
    with pytest.raises(InvalidModelError, match="fall_horizon"):
        type(model)(model.network, model.structure, model.limits, cpt_source="x", fall_horizon="a while")


TYPICAL = {"biped": [0.018, 0.004, 0.004, 0.06, 0.0, 0.007], "quadruped": [0.017, 0.006, 0.004, 0.036, 0.0, 0.009]}


def _typical_of_one_node_dropped(data):
    del data["measurements"][2]["typical"]


def _typical_not_a_number(value):
    return lambda data: data["measurements"][0]["typical"].update({"quadruped": value})


def test_typical_readings_read_back_and_older_files_have_none(tmp_path):
    model = paper_model()
    model.typical_readings = TYPICAL
    save_model(model, tmp_path / "m")
    assert load_model(tmp_path / "m").typical_readings == {gait: tuple(row) for gait, row in TYPICAL.items()}
    edit_metadata(tmp_path / "m.json", lambda data: [entry.pop("typical") for entry in data["measurements"]])
    assert load_model(tmp_path / "m").typical_readings is None  # as written before 2026-12-24


@pytest.mark.parametrize("edit, message", [
    (_typical_of_one_node_dropped, "'typical' reading for every node or none, got 5 of 6"),
    (_typical_not_a_number("small"), r"'measurements\[0\]\.typical\.quadruped' must be a finite number"),
    (_typical_not_a_number(float("nan")), r"'measurements\[0\]\.typical\.quadruped' must be a finite number"),
])
def test_bad_typical_readings_are_named(tmp_path, edit, message):
    model = paper_model()
    model.typical_readings = TYPICAL
    save_model(model, tmp_path / "m")
    edit_metadata(tmp_path / "m.json", edit)
    with pytest.raises(InvalidModelError, match=message):
        load_model(tmp_path / "m")


@pytest.mark.parametrize("readings", [
    {"biped": TYPICAL["biped"]},  # a gait missing
    {**TYPICAL, "quadruped": TYPICAL["quadruped"][:5]},  # a node missing
    {**TYPICAL, "quadruped": [float("nan")] * 6},
    {**TYPICAL, "crawl": TYPICAL["biped"]},  # a gait the model does not have
])
def test_a_model_refuses_typical_readings_that_are_not_one_per_gait_and_node(readings):
    model = paper_model()
    with pytest.raises(InvalidModelError, match="typical_readings: one finite reading per measured node"):
        model.typical_readings = readings
    assert model.typical_readings is None


def counts_of(model, rows_per_column=40.0, seed=0):
    """Dirichlet counts that give ``model``'s CPTs: each column's probabilities times a random count of rows."""
    from falling_risk.network import conditional_true, node_states

    rng = np.random.default_rng(seed)
    states = node_states(model.structure, model.gaits)
    counts = {}
    for node in (*model.structure.factors, model.structure.fall):
        p = conditional_true(model.network, node, model.structure.parents_of(node), states)
        counts[node] = np.stack([1 - p, p], axis=-1) * rng.uniform(1, rows_per_column, p.shape)[..., None]
    return counts


def test_cpt_counts_read_back_exactly_and_older_files_have_none(tmp_path):
    model = paper_model()
    assert model.cpt_counts is None  # the hand-set model: no counts
    model.cpt_counts = counts_of(model)
    save_model(model, tmp_path / "m")
    loaded = load_model(tmp_path / "m").cpt_counts
    assert set(loaded) == {"Y1", "Y2", "Y3", "Z"}
    for node, table in model.cpt_counts.items():
        np.testing.assert_array_equal(loaded[node], table)
    edit_metadata(tmp_path / "m.json", lambda data: data.pop("cpt_counts"))  # as written before 2026-12-24
    assert load_model(tmp_path / "m").cpt_counts is None
    save_model(paper_model(), tmp_path / "h")
    assert json.loads((tmp_path / "h.json").read_text())["cpt_counts"] is None


def _counts_edit(edit):
    def apply(data):
        edit(data["cpt_counts"])
    return apply


@pytest.mark.parametrize("edit, message", [
    (lambda counts: counts.update({"Z": "many"}), r"'cpt_counts\.Z' must be nested lists of numbers"),
    (lambda counts: counts["Y1"].__setitem__(0, [[1.0, 2.0]]), r"'cpt_counts\.Y1' must be nested lists of numbers"),
    (lambda counts: counts.pop("Y2"), r"one table of counts for each of \['Y1', 'Y2', 'Y3', 'Z'\]"),
    (lambda counts: counts.update({"Y3": [[1.0, 2.0]]}), r"cpt_counts\['Y3'\]: expected shape \(2, 2, 2\) \(parents \['X5', 'X6'\]"),
    (lambda counts: counts["Z"][0][0][0].__setitem__(0, [-1.0, 2.0]), "finite and non-negative"),
    (lambda counts: counts["Z"][0][0][0].__setitem__(0, [1.0, 1.0]), "do not give the CPT of Z"),
])
def test_bad_cpt_counts_are_named(tmp_path, edit, message):
    model = paper_model()
    model.cpt_counts = counts_of(model)
    save_model(model, tmp_path / "m")
    edit_metadata(tmp_path / "m.json", _counts_edit(edit))
    with pytest.raises(InvalidModelError, match=message):
        load_model(tmp_path / "m")


def test_reseal_drops_the_counts_of_an_edited_cpt_and_keeps_those_of_an_unchanged_one(tmp_path):
    model = paper_model()
    model.cpt_counts = counts_of(model)
    save_model(model, tmp_path / "m")
    network = tmp_path / "m.bifxml"
    network.write_text(network.read_text().replace("<TABLE>", "<TABLE> ", 1))  # the same CPTs, other text
    reseal_model(tmp_path / "m")
    assert load_model(tmp_path / "m").cpt_counts is not None
    network.write_text(network.read_text().replace("0.99 0.01", "0.98 0.02", 1))  # Y1's leak, as another tool
    reseal_model(tmp_path / "m")
    resealed = load_model(tmp_path / "m")
    assert resealed.cpt_counts is None and json.loads((tmp_path / "m.json").read_text())["cpt_counts"] is None
