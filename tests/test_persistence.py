"""Saving and loading: exact round trips, standard files, atomic writes, clear errors."""

import json
import os

import numpy as np
import pytest
from pgmpy.readwrite import BIFReader, XMLBIFReader

from falling_risk import InvalidModelError, load_model, paper_model, save_model
from falling_risk import persistence

from random_models import random_measurements, random_model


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


@pytest.mark.parametrize("format, reader", [("xmlbif", XMLBIFReader), ("bif", BIFReader)])
def test_network_file_reads_back_with_pgmpy_alone(tmp_path, format, reader):
    model = paper_model()
    save_model(model, tmp_path / "m", format=format)
    network = reader(path=str(tmp_path / f"m.{format}")).get_model()
    assert network.check_model()
    _same_cpts(model.network, network)


def test_metadata_records_units_limits_meanings_and_version(tmp_path):
    meta = json.loads(save_model(paper_model(), tmp_path / "m").read_text())
    assert meta["format_version"] == persistence.FORMAT_VERSION
    assert meta["cpt_source"] == "hand-set"
    assert meta["measurements"][0]["unit"] == "m" and meta["measurements"][3]["unit"] == "rad/s"
    assert meta["measurements"][0]["x_max"] == {"biped": 0.05, "quadruped": 0.076}
    assert "internal model error" in meta["factor_meanings"]["Y1"]


def test_load_accepts_any_of_the_two_paths(tmp_path):
    save_model(paper_model(), tmp_path / "m")
    for path in ("m", "m.json", "m.xmlbif"):
        assert load_model(tmp_path / path).gaits == ("biped", "quadruped")


def _saved(tmp_path):
    save_model(paper_model(), tmp_path / "m")
    return tmp_path / "m.xmlbif", tmp_path / "m.json"


def test_truncated_network_file_is_detected(tmp_path):
    network, _ = _saved(tmp_path)
    network.write_text(network.read_text()[:500])
    with pytest.raises(InvalidModelError, match="does not match the SHA-256"):
        load_model(tmp_path / "m")


def test_malformed_network_file_is_named(tmp_path):
    network, meta = _saved(tmp_path)
    text = network.read_text()[:500]
    network.write_text(text)
    data = json.loads(meta.read_text())
    data["network_sha256"] = persistence.hashlib.sha256(text.encode()).hexdigest()
    meta.write_text(json.dumps(data))
    with pytest.raises(InvalidModelError, match=r"m\.xmlbif: not a readable xmlbif network"):
        load_model(tmp_path / "m")


def test_corrupt_metadata_is_named(tmp_path):
    _, meta = _saved(tmp_path)
    meta.write_text(meta.read_text()[:40])
    with pytest.raises(InvalidModelError, match=r"m\.json: not valid JSON"):
        load_model(tmp_path / "m")


def _set_version(version):
    def edit(data):
        data["format_version"] = version
    return edit


def _drop_fall_role(data):
    del data["roles"]["fall"]


def _negative_x_max(data):
    data["measurements"][1]["x_max"]["biped"] = -1.0


def _unknown_network_format(data):
    data["network_format"] = "xdsl"


@pytest.mark.parametrize(
    "edit, message",
    [
        (_set_version(0), "unknown 'format_version' 0"),
        (_set_version(2), "unknown 'format_version' 2"),
        (_set_version("1"), "unknown 'format_version' '1'"),
        (_drop_fall_role, "missing key 'roles.fall'"),
        (_negative_x_max, r"x_max\['biped'\]\[X2\]"),
        (_unknown_network_format, "unknown 'network_format' 'xdsl'"),
    ],
)
def test_bad_metadata_is_named(tmp_path, edit, message):
    _, meta = _saved(tmp_path)
    data = json.loads(meta.read_text())
    edit(data)
    meta.write_text(json.dumps(data))
    with pytest.raises(InvalidModelError, match=message):
        load_model(tmp_path / "m")


def test_missing_files_are_named(tmp_path):
    with pytest.raises(InvalidModelError, match="metadata file not found"):
        load_model(tmp_path / "nothing")
    network, _ = _saved(tmp_path)
    network.unlink()
    with pytest.raises(InvalidModelError, match="network file not found"):
        load_model(tmp_path / "m")


def test_interrupted_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    network, meta = _saved(tmp_path)
    before = network.read_text(), meta.read_text()

    def crash(*_):
        raise KeyboardInterrupt  # the process is stopped mid-write

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(KeyboardInterrupt):
        save_model(random_model(5), tmp_path / "m")
    assert (network.read_text(), meta.read_text()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "m.xmlbif"]  # no temp file left
    load_model(tmp_path / "m")


def test_interruption_between_the_two_files_is_detected_not_mixed(tmp_path, monkeypatch):
    _saved(tmp_path)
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
    assert (tmp_path / "m.xmlbif").stat().st_mode & 0o044 == 0o044
