"""EM with the X evidence as the core reads it: exact against the core, and it recovers a known model."""

import numpy as np
import pandas as pd
import pytest
from learning_data import MODEL, STRUCTURE, flat_model, sampled_rows
from random_models import random_measurements, random_model

from falling_risk import NetworkStructure
from falling_risk.network import conditional_true, node_states
from learning.base import InvalidTrainingDataError
from learning.em import SoftEvidenceEM

STATES = node_states(STRUCTURE, MODEL.gaits)


def p_true(model, node):
    return conditional_true(model.network, node, STRUCTURE.parents_of(node), STATES)


def own_gait_risk(model, rows):
    gait = np.array([model.gaits.index(g) for g in rows["gait"]])
    return model.risk_batch(rows[list(model.structure.measured)].to_numpy())[np.arange(len(rows)), gait]


def test_the_e_step_gives_the_cores_own_falling_risk():
    rows = sampled_rows(500, seed=1)
    em = SoftEvidenceEM(MODEL, max_iterations=0).fit(rows)
    core = own_gait_risk(MODEL, rows)
    falls = rows.drop(columns=list(STRUCTURE.factors)).assign(Z=1)  # log Pr(Z = 1 | x, gait) by the E-step's sums
    assert np.allclose(np.exp(em.score_samples(falls)), core, atol=1e-12)
    np.testing.assert_array_equal(em.predict_proba(rows)[:, 1], core)  # predictions are the core's own
    assert em.score(rows) == pytest.approx(em.log_likelihood_[0], abs=1e-15)  # score: the fitted model's likelihood


def test_with_labelled_factors_em_recovers_the_model_the_rows_came_from():
    rows = sampled_rows(10000, seed=2)
    em = SoftEvidenceEM(flat_model(), max_iterations=40).fit(rows)  # largest error 0.03 after 40 iterations
    for node in (*STRUCTURE.factors, STRUCTURE.fall):
        assert np.abs(p_true(em.model_, node) - p_true(MODEL, node)).max() < 0.08, node
    assert np.all(np.diff(em.log_likelihood_) > -1e-9)  # EM never loses likelihood


def test_with_latent_factors_the_likelihood_rises_and_the_risk_moves_to_the_truth():
    rows = sampled_rows(5000, seed=3).drop(columns=list(STRUCTURE.factors))
    em = SoftEvidenceEM(flat_model(), max_iterations=30).fit(rows)
    assert np.all(np.diff(em.log_likelihood_) > -1e-9)
    assert em.log_likelihood_[-1] > em.log_likelihood_[0] + 0.01
    truth = own_gait_risk(MODEL, rows)
    start = own_gait_risk(flat_model(), rows)
    assert np.abs(em.predict_proba(rows)[:, 1] - truth).mean() < 0.5 * np.abs(start - truth).mean()


def test_with_latent_factors_a_factor_whose_states_are_swapped_fits_exactly_as_well():
    # Y1 turned over (its CPT 1 - p, Z's table flipped along Y1): the same Pr(Z | x, gait), so (x, gait, Z) cannot
    # tell the two apart, and EM keeps the meaning its start gives the factor.
    tables = {node: p_true(MODEL, node) for node in (*STRUCTURE.factors, STRUCTURE.fall)}
    tables.update(Y1=1.0 - tables["Y1"], Z=np.flip(tables["Z"], axis=STRUCTURE.parents_of("Z").index("Y1")))
    swapped = type(MODEL).from_tables(STRUCTURE, MODEL.limits, tables, cpt_source="test")
    rows = sampled_rows(10000, seed=5).drop(columns=list(STRUCTURE.factors))
    fits = [SoftEvidenceEM(start, max_iterations=30).fit(rows) for start in (MODEL, swapped)]
    np.testing.assert_allclose(fits[0].log_likelihood_, fits[1].log_likelihood_, rtol=0, atol=1e-14)
    np.testing.assert_allclose(p_true(fits[0].model_, "Y1"), 1.0 - p_true(fits[1].model_, "Y1"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fits[0].predict_proba(rows), fits[1].predict_proba(rows), rtol=0, atol=1e-14)


@pytest.mark.parametrize("change, match", [
    (lambda r: r.assign(X1=np.nan), "X1"),
    (lambda r: r.assign(gait="hopping"), "gait"),
    (lambda r: r.assign(Z=2), "Z"),
    (lambda r: r.drop(columns="X6"), "X6"),
])
def test_bad_rows_are_refused_by_name(change, match):
    with pytest.raises(InvalidTrainingDataError, match=match):
        SoftEvidenceEM(MODEL, max_iterations=1).fit(change(sampled_rows(50)))


def test_a_factor_without_labels_is_summed_out_of_the_likelihood():
    # Rows that label Y1 and Y3 but not Y2: each row's likelihood is the sum over Y2 of the fully labelled ones.
    rows = sampled_rows(300, seed=3)
    em = SoftEvidenceEM(MODEL, max_iterations=0).fit(rows)
    latent = np.exp(em.score_samples(rows.drop(columns="Y2")))
    labelled = sum(np.exp(em.score_samples(rows.assign(Y2=state))) for state in (0, 1))
    np.testing.assert_allclose(latent, labelled, rtol=1e-12, atol=0)
    assert not np.allclose(latent, np.exp(em.score_samples(rows)))  # Y2's labels did count


def test_the_constructor_keeps_its_parameters_and_fit_checks_them():
    em = SoftEvidenceEM(MODEL, max_iterations=-1, prior="BDeu")
    assert em.get_params()["max_iterations"] == -1 and em.get_params()["prior"] == "BDeu"
    with pytest.raises(ValueError, match="max_iterations"):
        em.fit(sampled_rows(50))
    with pytest.raises(ValueError, match="prior: expected one of"):
        em.set_params(max_iterations=1).fit(sampled_rows(50))


@pytest.mark.parametrize("seed", range(12))
def test_on_random_structures_the_e_step_is_the_cores_risk(seed):
    # Factors that share measured parents, have none, or do not reach Z; one to three gaits.
    model = random_model(seed)
    x = np.abs(random_measurements(seed, model, 200))
    gaits = np.array(model.gaits)[np.arange(200) % len(model.gaits)]
    core = model.risk_batch(x)[np.arange(200), np.arange(200) % len(model.gaits)]
    rows = pd.DataFrame(x, columns=list(model.structure.measured)).assign(gait=gaits, Z=(core > 0.5).astype(int))
    em = SoftEvidenceEM(model, max_iterations=0).fit(rows)  # (random CPTs hold 0s and 1s: Z a possible label)
    assert np.allclose(np.exp(em.score_samples(rows.assign(Z=1))), core, atol=1e-12)


def test_a_latent_factor_starts_as_its_measured_parent_and_one_without_is_refused():
    from learning.pipeline import start_model
    from learning.structure import with_speed_factor
    from robot.episode.measurements import limits_with_speed

    limits = limits_with_speed(MODEL.limits)
    rows = sampled_rows(400, seed=2).assign(X7=lambda r: np.where(np.arange(len(r)) % 2, 0.07, 0.0))
    start = start_model(with_speed_factor(MODEL.structure, "X7"), rows, MODEL, limits)
    p_y4 = start.network.get_cpds("Y4").get_values()[1]  # Pr(Y4 = 1 | X7 = 0), Pr(Y4 = 1 | X7 = 1)
    assert p_y4[0] < 0.1 < 0.9 < p_y4[1]
    orphan = NetworkStructure(MODEL.structure.measured, (*MODEL.structure.factors, "Y4"),
                              {**MODEL.structure.parents, "Y4": ("gait",), "Z": ("Y1", "Y2", "Y3", "Y4", "gait")})
    with pytest.raises(InvalidTrainingDataError, match="factor Y4 has no label and no measured parent"):
        start_model(orphan, rows, MODEL)


def test_the_fitted_model_carries_the_dirichlet_posterior_its_tables_came_from():
    rows = sampled_rows(800, seed=3).drop(columns=list(STRUCTURE.factors))  # latent factors: expected counts
    em = SoftEvidenceEM(flat_model(), prior="dirichlet", pseudo_counts=0.5, max_iterations=4).fit(rows)
    counts = em.model_.cpt_counts
    for node in (*STRUCTURE.factors, STRUCTURE.fall):
        np.testing.assert_allclose(counts[node][..., 1] / counts[node].sum(axis=-1), p_true(em.model_, node),
                                   atol=1e-12)
        assert counts[node].sum() == pytest.approx(len(rows) + 0.5 * counts[node].size, rel=1e-12), node  # each row once
    again = SoftEvidenceEM(em.model_, prior="dirichlet", pseudo_counts=0.5, max_iterations=1).fit(rows)
    assert not np.allclose(again.model_.cpt_counts["Z"], counts["Z"])  # the next E-step's counts, not the start's
    assert SoftEvidenceEM(MODEL, max_iterations=0).fit(rows).model_.cpt_counts is None  # the start's tables
