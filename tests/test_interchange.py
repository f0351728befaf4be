"""Interchange with pyAgrum, the second BN tool: its files load here, and it computes the same risk."""

import itertools
import warnings

import numpy as np
import pytest

from falling_risk import InvalidModelError, RoundedTableWarning, load_model, paper_model, reseal_model

from model_files import saved
from random_models import random_measurements, random_model

gum = pytest.importorskip("pyagrum")

#: The paper's hand-set tables have at most 6 significant digits, so pyAgrum writes them exactly.
MODELS = {"paper": paper_model, "random": lambda: random_model(11), "random, 3 gaits": lambda: random_model(4)}


@pytest.fixture(params=list(MODELS))
def model(request):
    return MODELS[request.param]()


def _rounding_warnings(action):
    """Run ``action`` and return its result and the RoundedTableWarnings it emitted (no other warning)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = action()
    assert all(issubclass(w.category, RoundedTableWarning) for w in caught), [str(w.message) for w in caught]
    return result, [str(w.message) for w in caught]


def _assignments(cpd):
    """Every assignment of a pgmpy CPT's parents, as {variable: state name}."""
    parents = cpd.variables[1:]
    for states in itertools.product(*(cpd.state_names[p] for p in parents)):
        yield dict(zip(parents, states))


def test_pyagrum_reads_the_saved_network_with_the_same_cpts(tmp_path, model):
    network, _ = saved(tmp_path, model)
    assert network.suffix == ".bifxml"
    bn = gum.loadBN(str(network))
    assert set(bn.names()) == set(model.network.nodes())
    for cpd in model.network.get_cpds():
        labels = bn.variable(cpd.variable).labels()
        for assignment in _assignments(cpd):
            ours = [cpd.get_value(**{cpd.variable: state}, **assignment) for state in labels]
            np.testing.assert_array_equal(bn.cpt(cpd.variable)[assignment], ours)


def test_a_network_resaved_by_pyagrum_reseals_and_loads_within_1e_6(tmp_path, model):
    network, _ = saved(tmp_path, model)
    gum.saveBN(gum.loadBN(str(network)), str(network))  # 6 significant digits
    with pytest.raises(InvalidModelError, match="reseal_model"):
        load_model(tmp_path / "m")
    _rounding_warnings(lambda: reseal_model(tmp_path / "m"))
    loaded, notes = _rounding_warnings(lambda: load_model(tmp_path / "m"))
    if model.cpt_source == "random":
        assert notes and all("has a column summing to 1 only within" in note for note in notes)
    assert loaded.limits == model.limits and loaded.gaits == model.gaits
    x = random_measurements(0, model, 500)
    assert np.abs(loaded.risk_batch(x) - model.risk_batch(x)).max() <= 1e-6
    x[::3, 0] = np.nan
    worst = loaded.risk_batch(x, on_missing="worst_case") - model.risk_batch(x, on_missing="worst_case")
    assert np.abs(worst).max() <= 1e-6


def test_a_cpt_edited_in_pyagrum_is_refused_until_resealed(tmp_path):
    network, _ = saved(tmp_path)
    bn = gum.loadBN(str(network))
    bn.cpt("Z")[{"Y1": "0", "Y2": "0", "Y3": "0", "gait": "biped"}] = [0.9, 0.1]
    gum.saveBN(bn, str(network))
    with pytest.raises(InvalidModelError, match=r"m\.bifxml: content does not match the SHA-256 in m\.json.*reseal_model"):
        load_model(tmp_path / "m")
    reseal_model(tmp_path / "m")
    edited = load_model(tmp_path / "m")
    assert edited.risk([0.0] * 6)["biped"] > paper_model().risk([0.0] * 6)["biped"] + 0.05


def _pyagrum_risk(bn, model, x):
    """S(a) by LazyPropagation: each X's CPT replaced by eq. 2's [1 - p, p], the gait observed."""
    p = model.evidence(x)  # (rows, gaits, measured)
    out = np.empty(p.shape[:2])
    for row, g in np.ndindex(*out.shape):
        for j, node in enumerate(model.structure.measured):
            bn.cpt(node).fillWith([1 - p[row, g, j], p[row, g, j]])
        engine = gum.LazyPropagation(bn)
        engine.setEvidence({model.structure.gait: model.gaits[g]})
        engine.makeInference()
        out[row, g] = engine.posterior(model.structure.fall)[{model.structure.fall: "1"}]
    return out


@pytest.mark.parametrize("seed", range(6))
def test_falling_risk_computed_in_pyagrum_agrees_to_1e_12(tmp_path, seed):
    model = random_model(seed, paper_structure=seed % 2 == 0)
    network, _ = saved(tmp_path, model)
    x = random_measurements(seed + 1, model, 8)
    expected = _pyagrum_risk(gum.loadBN(str(network)), model, x)
    assert np.abs(model.risk_batch(x) - expected).max() <= 1e-12
