"""Model files as a hostile user would write them.

Every broken file must be an InvalidModelError that names the field (never
another exception type), and a file that does load must give finite risks in
[0, 1], with or without missing readings.
"""

import copy
import json
import tempfile
from functools import reduce
from operator import getitem
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from falling_risk import InvalidMeasurementError, InvalidModelError, load_model, paper_model
from falling_risk.limits import X_MAX_MIN

from model_files import edit_metadata, saved, set_network_hash

#: Risks are polynomials in the CPT entries, evaluated in floats: they may
#: leave [0, 1] by a few ulps (about 1e-15), never by more.
ROUND_OFF = 1e-12

NOMINAL = [0.01, 0.005, 0.02, 0.05, 0.0, 0.0]


def _set(dotted, value):
    """An edit that sets the metadata field at ``dotted`` (``"measurements.0.x_max.biped"``)."""
    *parents, last = [int(k) if k.isdigit() else k for k in dotted.split(".")]

    def edit(data):
        reduce(getitem, parents, data)[last] = value
    return edit


@pytest.mark.parametrize(
    "edit, message",
    [
        (_set("measurements.0.x_max.biped", 1e-310),  # subnormal: 1/x_max is inf, and 0 * inf is NaN
         rf"'measurements\[0\]\.x_max\.biped' must be positive and finite, at least {X_MAX_MIN!r}"),
        (_set("measurements.2.x_max.quadruped", None), r"'measurements\[2\]\.x_max\.quadruped' must be a number, got null"),
        (_set("measurements.0.x_max.biped", "0.05"), r"'measurements\[0\]\.x_max\.biped' must be a number, got the string \"0\.05\""),
        (_set("measurements.0.x_max.biped", True), r"'measurements\[0\]\.x_max\.biped' must be a number, got the boolean true"),
        (_set("measurements.0.x_max.biped", float("nan")), r"'measurements\[0\]\.x_max\.biped' must be positive and finite"),
        (_set("measurements.0.x_max.biped", 10**400), r"'measurements\[0\]\.x_max\.biped' must be positive and finite"),
        (_set("measurements", None), "'measurements' must be a non-empty list of JSON objects, got null"),
        (_set("measurements.1", "X2"), "'measurements' must be a non-empty list of JSON objects"),
        (_set("measurements.1.unit", 3), r"'measurements\[1\]\.unit' must be a string, got the number 3"),
        (_set("measurements.1.node", "X9"), r"'measurements' must describe the nodes of 'roles\.measured'"),
        (_set("factor_meanings", ["Y1"]), "'factor_meanings' must be a JSON object, got the list"),
        (_set("factor_meanings.Q", "?"), r"unknown key 'factor_meanings\.Q'"),
        (_set("factor_meanings.Y1", None), r"'factor_meanings\.Y1' must be a string, got null"),
        (_set("network_file", "."), "'network_file' must be a plain file name"),
        (_set("network_file", "../m.bifxml"), "'network_file' must be a plain file name"),
        (_set("network_file", "/etc/m.bifxml"), "'network_file' must be a plain file name"),
        (_set("network_file", "sub/m.bifxml"), "'network_file' must be a plain file name"),
        (_set("network_file", "m\0.bifxml"), "'network_file' must be a plain file name"),
        (_set("network_file", "m\ud800.bifxml"), "'network_file' must be a plain file name"),
        (_set("network_file", "m.json"), "'network_file' must be a plain file name .* ending in .bifxml or .xmlbif"),
        (_set("network_sha256", "ABC"), "'network_sha256' must be 64 lowercase hexadecimal digits"),
        (_set("format_version", True), "'format_version' must be an integer, got the boolean true"),
        (_set("format_version", 1.0), "'format_version' must be an integer, got the number 1.0"),
        (_set("format", None), "'format' must be the string 'falling-risk-model', got null"),
        (_set("cpt_source", 3), "'cpt_source' must be a string, got the number 3"),
        (_set("gaits", []), "'gaits' must be a non-empty list of distinct non-empty strings, got the list \\[\\]"),
        (_set("gaits", ["biped", "biped"]), "'gaits' must be a non-empty list of distinct"),
        (_set("roles.measured", "X1"), r"'roles\.measured' must be a non-empty list"),
        (_set("roles.fall", ""), r"'roles\.fall' must be a non-empty string, got the string \"\""),
        (_set("roles.gait", "X1"), r"structure: node names used twice: \['X1'\]"),
        (lambda data: data.pop("cpt_source"), "missing key 'cpt_source'"),
    ],
)
def test_a_bad_metadata_field_is_named(tmp_path, edit, message):
    _, meta = saved(tmp_path)
    edit_metadata(meta, edit)
    with pytest.raises(InvalidModelError, match=message) as error:
        load_model(tmp_path / "m")
    assert str(error.value).startswith(str(meta))


def test_metadata_that_is_not_an_object_is_named(tmp_path):
    _, meta = saved(tmp_path)
    meta.write_text("[1, 2]")
    with pytest.raises(InvalidModelError, match=r"m\.json: the metadata must be a JSON object, got the list \[1, 2\]"):
        load_model(tmp_path / "m")


@pytest.mark.parametrize("path", [None, 3, b"m", ["m"]])
def test_a_path_that_is_not_a_path_is_named(path):
    with pytest.raises(InvalidModelError, match="path: expected a str or os.PathLike naming a model"):
        load_model(path)


@pytest.mark.parametrize("path", ["", "."])
def test_a_path_without_a_name_is_named(path):
    with pytest.raises(InvalidModelError, match="does not name a model file"):
        load_model(path)


def test_a_non_utf8_network_file_is_named(tmp_path):
    network, meta = saved(tmp_path)
    network.write_bytes(network.read_bytes().replace(b"Y1", b"Y\xff", 1))
    set_network_hash(network, meta)
    with pytest.raises(InvalidModelError, match=r"m\.bifxml: not UTF-8 text"):
        load_model(tmp_path / "m")


def test_a_folder_in_place_of_the_network_file_is_named(tmp_path):
    network, _ = saved(tmp_path)
    network.unlink()
    network.mkdir()
    with pytest.raises(InvalidModelError, match=r"m\.bifxml: cannot read the network file"):
        load_model(tmp_path / "m")


def test_a_folder_in_place_of_the_metadata_is_named(tmp_path):
    (tmp_path / "m.json").mkdir()
    with pytest.raises(InvalidModelError, match=r"m\.json: cannot read the model metadata file"):
        load_model(tmp_path / "m")


@pytest.mark.parametrize(
    "readings",
    [
        ["0.01", "0.005", "0.02", "0.05", "0.0", "0.0"],  # numbers written as strings are not converted
        [True, False, True, False, True, False],
        [True, 0.005, 0.02, 0.05, 0.0, 0.0],  # a bool among floats, which numpy would make 1.0
        np.zeros(6, dtype=bool),
        [None, 0.005, 0.02, 0.05, 0.0, 0.0],
        np.zeros(6, dtype=complex),
    ],
)
@pytest.mark.parametrize("method", ["risk", "risk_batch", "evidence", "factor_probabilities"])
def test_readings_that_are_not_numbers_are_refused(model, readings, method):
    with pytest.raises(InvalidMeasurementError, match="not numeric"):
        getattr(model, method)(readings)


# The property test: one mutation of a valid saved model at a time.

HOSTILE_VALUES = [
    None, True, False, 0, 1, -1, -1.0, 5e-324, 1e-310, X_MAX_MIN, 1e308, -1e308, 10**400,
    float("nan"), float("inf"), float("-inf"), "", "0.05", "X1", [], {}, [1.0], {"X1": 1},
]


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A valid saved model: (network file name, its bytes, the metadata)."""
    network, meta = saved(tmp_path_factory.mktemp("base"))
    return network.name, network.read_bytes(), json.loads(meta.read_text())


def _key_paths(value, path=()):
    """Every field and nested field of a JSON value, as key paths (the root is the empty path)."""
    yield path
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield from _key_paths(item, (*path, key))


def _mutate_metadata(metadata, draw):
    path = draw(st.sampled_from(list(_key_paths(metadata))))
    operation = draw(st.sampled_from(["replace", "delete", "add"]))
    value = draw(st.sampled_from(HOSTILE_VALUES))
    if not path:
        return value if operation == "replace" else metadata
    metadata = copy.deepcopy(metadata)
    parent = reduce(getitem, path[:-1], metadata)
    if operation == "replace":
        parent[path[-1]] = value
    elif operation == "delete":
        del parent[path[-1]]
    elif isinstance(parent, list):
        parent.append(value)
    else:
        parent["unexpected"] = value
    return metadata


def _mutate_network(data, draw):
    position = draw(st.integers(0, len(data) - 1))
    kind = draw(st.sampled_from(["truncate", "flip", "non-utf8"]))
    if kind == "truncate":
        return data[:position]
    if kind == "flip":
        return data[:position] + bytes([data[position] ^ draw(st.integers(1, 255))]) + data[position + 1:]
    return data[:position] + b"\xff\xfe" + data[position:]


def _assert_risks_are_probabilities(model):
    rng = np.random.default_rng(0)
    n = len(model.structure.measured)
    x = rng.normal(0, 0.1, (40, n)) * rng.choice([0.0, 1.0, 1e3], (40, n))
    dropped = x.copy()
    dropped[::3, 0] = np.nan
    dropped[1::3] = np.inf
    for values in (model.risk_batch(x), model.risk_batch(dropped, on_missing="worst_case"),
                   model.factor_probabilities(dropped, on_missing="worst_case"),
                   model.evidence(dropped, on_missing="worst_case")):
        assert np.isfinite(values).all()
        assert (values >= -ROUND_OFF).all() and (values <= 1 + ROUND_OFF).all()


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_a_mutated_model_file_is_refused_with_invalid_model_error_or_is_safe(base, data):
    network_name, network_bytes, metadata = base
    with tempfile.TemporaryDirectory() as folder:
        network, meta = Path(folder) / network_name, Path(folder) / "m.json"
        if data.draw(st.booleans(), label="mutate the network file"):
            network.write_bytes(_mutate_network(network_bytes, data.draw))
            meta.write_text(json.dumps(metadata))
            if data.draw(st.booleans(), label="record its hash, so that the parser meets it"):
                set_network_hash(network, meta)
        else:
            network.write_bytes(network_bytes)
            meta.write_text(json.dumps(_mutate_metadata(metadata, data.draw)))
        try:
            model = load_model(meta)
        except InvalidModelError as error:
            event(f"refused: {str(error).split(': ', 1)[1][:40]}")
            return
        event("loaded")
        _assert_risks_are_probabilities(model)


def test_an_untouched_copy_loads(base, tmp_path):
    """The property test above is not vacuous: its base files load."""
    network_name, network_bytes, metadata = base
    (tmp_path / network_name).write_bytes(network_bytes)
    (tmp_path / "m.json").write_text(json.dumps(metadata))
    _assert_risks_are_probabilities(load_model(tmp_path / "m"))
    assert load_model(tmp_path / "m").risk(NOMINAL) == paper_model().risk(NOMINAL)
