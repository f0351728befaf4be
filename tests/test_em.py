"""EM with the X evidence as the core reads it: exact against the core, and it recovers a known model."""

import numpy as np
import pandas as pd
import pytest

from falling_risk import paper_model
from falling_risk.evidence import probability_true
from falling_risk.network import conditional_true, node_states
from learning.em import SoftEvidenceEM
from learning.parameters import InvalidTrainingDataError
from random_models import random_measurements, random_model

MODEL = paper_model()
STRUCTURE = MODEL.structure
MEASURED = list(STRUCTURE.measured)


def sampled_rows(n_rows, seed=0, model=MODEL):
    """Rows drawn from ``model`` itself: x, then X from eq. 2, Y and Z from the CPTs."""
    rng = np.random.default_rng(seed)
    gaits = model.gaits
    gait = rng.integers(0, len(gaits), n_rows)
    x = np.abs(rng.normal(0.0, 1.0, (n_rows, len(MEASURED)))) * np.stack([model.limits.sigma(g) for g in gaits])[gait]
    states = node_states(STRUCTURE, gaits)
    value = {"gait": gait}
    p = probability_true(x, np.stack([model.limits.sigma(g) for g in gaits])[gait])
    for i, node in enumerate(MEASURED):
        value[node] = (rng.random(n_rows) < p[:, i]).astype(int)
    for node in (*STRUCTURE.factors, STRUCTURE.fall):
        table = conditional_true(model.network, node, STRUCTURE.parents_of(node), states)
        value[node] = (rng.random(n_rows) < table[tuple(value[q] for q in STRUCTURE.parents_of(node))]).astype(int)
    rows = pd.DataFrame(x, columns=MEASURED).assign(gait=np.array(gaits)[gait], Z=value["Z"])
    return rows.assign(**{y: value[y] for y in STRUCTURE.factors})


def uniform_model():
    shapes = {node: tuple(2 if p != "gait" else len(MODEL.gaits) for p in STRUCTURE.parents_of(node))
              for node in (*STRUCTURE.factors, STRUCTURE.fall)}
    return type(MODEL).from_tables(STRUCTURE, MODEL.limits, {n: np.full(s, 0.3) for n, s in shapes.items()},
                                   cpt_source="test")


def test_the_e_step_gives_the_cores_own_falling_risk():
    rows = sampled_rows(500, seed=1)
    em = SoftEvidenceEM(MODEL, max_iterations=0).fit(rows)
    gait = np.array([MODEL.gaits.index(g) for g in rows["gait"]])
    core = MODEL.risk_batch(rows[MEASURED].to_numpy())[np.arange(len(rows)), gait]
    assert np.allclose(em.predict_risk(rows), core, atol=1e-12)


def test_with_labelled_factors_em_recovers_the_model_the_rows_came_from():
    rows = sampled_rows(10000, seed=2)
    em = SoftEvidenceEM(uniform_model(), max_iterations=40).fit(rows)  # largest error 0.03 after 40 iterations
    states = node_states(STRUCTURE, MODEL.gaits)
    for node in (*STRUCTURE.factors, STRUCTURE.fall):
        truth = conditional_true(MODEL.network, node, STRUCTURE.parents_of(node), states)
        fitted = conditional_true(em.model_.network, node, STRUCTURE.parents_of(node), states)
        assert np.abs(fitted - truth).max() < 0.08, node
    assert np.all(np.diff(em.log_likelihood_) > -1e-9)  # EM never loses likelihood


def test_with_latent_factors_the_likelihood_rises_and_the_risk_moves_to_the_truth():
    rows = sampled_rows(5000, seed=3).drop(columns=list(STRUCTURE.factors))
    em = SoftEvidenceEM(uniform_model(), max_iterations=30).fit(rows)
    assert np.all(np.diff(em.log_likelihood_) > -1e-9)
    assert em.log_likelihood_[-1] > em.log_likelihood_[0] + 0.01
    gait = np.array([MODEL.gaits.index(g) for g in rows["gait"]])
    truth = MODEL.risk_batch(rows[MEASURED].to_numpy())[np.arange(len(rows)), gait]
    start = SoftEvidenceEM(uniform_model(), max_iterations=0).fit(rows).predict_risk(rows)
    assert np.abs(em.predict_risk(rows) - truth).mean() < 0.5 * np.abs(start - truth).mean()


@pytest.mark.parametrize("change, match", [
    (lambda r: r.assign(X1=np.nan), "X1"),
    (lambda r: r.assign(gait="hopping"), "gait"),
    (lambda r: r.assign(Z=2), "Z"),
    (lambda r: r.drop(columns="X6"), "X6"),
    (lambda r: r.drop(columns="Y2"), "label all factors"),
])
def test_bad_rows_are_refused_by_name(change, match):
    with pytest.raises(InvalidTrainingDataError, match=match):
        SoftEvidenceEM(MODEL, max_iterations=1).fit(change(sampled_rows(50)))


@pytest.mark.parametrize("seed", range(12))
def test_on_random_structures_the_e_step_is_the_cores_risk(seed):
    # Factors that share measured parents, have none, or do not reach Z; one to three gaits.
    model = random_model(seed)
    x = np.abs(random_measurements(seed, model, 200))
    gaits = np.array(model.gaits)[np.arange(200) % len(model.gaits)]
    core = model.risk_batch(x)[np.arange(200), np.arange(200) % len(model.gaits)]
    rows = pd.DataFrame(x, columns=list(model.structure.measured)).assign(gait=gaits, Z=(core > 0.5).astype(int))
    em = SoftEvidenceEM(model, max_iterations=0).fit(rows)  # (random CPTs hold 0s and 1s: Z a possible label)
    assert np.allclose(em.predict_risk(rows), core, atol=1e-12)
