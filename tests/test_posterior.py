"""Credible intervals of S from the CPT counts: coverage, shrinkage, unseen columns, bounds, bad input."""

import numpy as np
import pytest
from falling_risk import FallingRiskModel, InvalidMeasurementError, InvalidModelError, load_model, paper_model, save_model
from falling_risk.network import conditional_true, node_states
from falling_risk.posterior import beta_draws
from random_models import random_measurements, random_structure


def learned_from_rows(seed: int, n_rows: int, scale: float = 1.0):
    """A model learned from ``n_rows`` fully observed rows of a network drawn from the uniform prior, and the truth.

    The counts are the uniform Beta(1, 1) prior plus the rows' counts (times ``scale``), so the posterior is exact.
    """
    rng = np.random.default_rng(seed)
    structure, limits = random_structure(rng)
    cards = {**{n: 2 for n in structure.nodes}, structure.gait: len(limits.gaits)}
    truth, counts = {}, {}
    state = {x: rng.integers(0, 2, n_rows) for x in structure.measured}
    state[structure.gait] = rng.integers(0, len(limits.gaits), n_rows)
    for node in (*structure.factors, structure.fall):
        parents = structure.parents_of(node)
        shape = tuple(cards[p] for p in parents)
        truth[node] = rng.random(shape)
        column = tuple(state[p] for p in parents)
        state[node] = (rng.random(n_rows) < truth[node][column]).astype(int)
        seen = np.zeros((*shape, 2))
        np.add.at(seen, (*column, state[node]), 1.0)
        counts[node] = 1.0 + scale * seen
    p_true = {node: c[..., 1] / c.sum(axis=-1) for node, c in counts.items()}
    learned = FallingRiskModel.from_tables(structure, limits, p_true, cpt_source="test", cpt_counts=counts)
    return learned, FallingRiskModel.from_tables(structure, limits, truth, cpt_source="truth")


def test_90_percent_interval_holds_the_true_risk_in_85_to_95_percent_of_readings():
    covered = []
    for seed in range(240):
        learned, truth = learned_from_rows(seed, n_rows=(10, 100, 1000)[seed % 3])
        x = random_measurements(seed, learned, 10)
        interval = learned.risk_interval_batch(x, level=0.9)
        s = truth.risk_batch(x)
        covered.append(((interval.low <= s) & (s <= interval.high)).ravel())
    coverage = np.concatenate(covered).mean()
    assert 0.85 <= coverage <= 0.95, coverage


def test_posterior_mean_of_the_draws_is_the_models_risk():
    learned, _ = learned_from_rows(3, 200)
    x = random_measurements(3, learned, 20)
    draws = learned.posterior.draws(learned.evidence(x))
    # 1000 draws of S in [0, 1]: their mean lies within 4 standard errors of the exact mean
    error = np.abs(draws.mean(axis=-1) - learned.risk_batch(x))
    assert (error <= 4 * draws.std(axis=-1) / np.sqrt(draws.shape[-1]) + 1e-12).all()


def test_interval_shrinks_as_counts_grow_and_counts_are_reported():
    few, _ = learned_from_rows(5, 300)
    many, _ = learned_from_rows(5, 300, scale=100.0)  # the same CPTs, a hundred times the rows behind them
    x = random_measurements(5, few, 30)
    narrow, wide = many.risk_interval_batch(x), few.risk_interval_batch(x)
    assert np.allclose(narrow.mean, wide.mean, atol=0.02)
    assert (narrow.high - narrow.low < wide.high - wide.low).all()
    for node, rows in wide.column_counts.items():
        assert (many.risk_interval_batch(x).column_counts[node] > 50 * rows).all()


def test_interval_is_wide_where_the_column_was_never_seen():
    model = paper_like_model_with_counts(seen_rows=1e4)
    never = paper_like_model_with_counts(seen_rows=1e4, unseen_fall_column=True)
    x = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]  # a biped reading in that column with probability 0.5 (Pr(Y1 = 1))
    seen, unseen = model.risk_interval(x), never.risk_interval(x)
    assert seen.high[0] - seen.low[0] < 0.02
    assert unseen.high[0] - unseen.low[0] > 0.4  # 0.9 of a uniform Beta(1, 1), weighed by 0.5
    assert unseen.column_counts["Z"][0] == 0.0 and seen.column_counts["Z"][0] == 1e4


def paper_like_model_with_counts(seen_rows: float, unseen_fall_column: bool = False) -> FallingRiskModel:
    """The hand-set model, every column seen in ``seen_rows`` rows; optionally Z's column (Y1 = 1, rest 0) not at all."""
    handset = paper_model()
    structure, gaits = handset.structure, handset.gaits
    states = node_states(structure, gaits)
    counts, p_true = {}, {}
    for node in (*structure.factors, structure.fall):
        p = conditional_true(handset.network, node, structure.parents_of(node), states)
        counts[node] = seen_rows * np.stack([1.0 - p, p], axis=-1)
        p_true[node] = p
    if unseen_fall_column:
        column = tuple(1 if parent == "Y1" else 0 for parent in structure.parents_of(structure.fall))
        counts[structure.fall][column] = 0.0
        p_true[structure.fall][column] = 0.5
    return FallingRiskModel.from_tables(structure, handset.limits, p_true, cpt_source="test", cpt_counts=counts)


def test_pessimistic_bound_with_a_missing_reading_is_above_every_filled_in_bound():
    learned, _ = learned_from_rows(8, 100)
    x = random_measurements(8, learned, 5)
    missing = x.copy()
    missing[:, 0] = np.nan
    worst = learned.risk_bound_batch(missing, 0.95, on_missing="worst_case")
    for fill in (0.0, 0.3, 3.0, 100.0):
        filled = x.copy()
        filled[:, 0] = fill
        assert (learned.risk_bound_batch(filled, 0.95) <= worst + 1e-12).all()
    with pytest.raises(InvalidMeasurementError, match="X1"):
        learned.risk_bound_batch(missing, 0.95)


def test_bound_and_interval_agree():
    learned, _ = learned_from_rows(9, 100)
    x = random_measurements(9, learned, 5)
    assert np.array_equal(learned.risk_bound_batch(x, 0.95), learned.risk_interval_batch(x, 0.9).high)


def test_saved_model_gives_the_same_intervals(tmp_path):
    learned, _ = learned_from_rows(4, 100)
    save_model(learned, tmp_path / "m")
    x = random_measurements(4, learned, 5)
    before, after = learned.risk_interval_batch(x), load_model(tmp_path / "m").risk_interval_batch(x)
    assert np.array_equal(before.low, after.low) and np.array_equal(before.high, after.high)


def test_model_without_counts_has_no_interval_and_bad_input_is_refused():
    with pytest.raises(InvalidModelError, match="no cpt_counts"):
        paper_model().risk_interval([0.0] * 6)
    learned, _ = learned_from_rows(2, 50)
    x = random_measurements(2, learned, 1)[0]
    for level in (0.0, 1.0, 1.5, True, "0.9"):
        with pytest.raises(ValueError, match="level"):
            learned.risk_interval(x, level=level)
    with pytest.raises(InvalidMeasurementError, match="one vector"):
        learned.risk_interval([x, x])
    with pytest.raises(InvalidMeasurementError):
        learned.risk_interval(np.full_like(x, np.nan))


def test_beta_draws_of_a_column_follow_its_posterior():
    draws = beta_draws(np.array([[30.0, 10.0], [0.0, 5.0]]), 20000, np.random.default_rng(1))
    assert abs(draws[:, 0].mean() - 0.25) < 0.005 and abs(draws[:, 0].var() - 0.25 * 0.75 / 41) < 5e-4
    assert (draws[:, 1] == 1.0).all()  # no count of state 0: the posterior sits at 1


def test_forecast_on_the_bound_is_never_below_the_risk_and_needs_counts():
    from robot.locomotion.forecast import FallingRiskForecast

    learned, _ = learned_from_rows(6, 30)
    x = random_measurements(6, learned, 17)
    pessimistic, mean = FallingRiskForecast(learned, risk_quantile=0.95)(x), FallingRiskForecast(learned)(x)
    assert (pessimistic >= mean).all() and (pessimistic > mean + 1e-6).any()
    with pytest.raises(InvalidModelError, match="no cpt_counts"):
        FallingRiskForecast(paper_model(), risk_quantile=0.95)
    counted = paper_like_model_with_counts(seen_rows=100.0)
    forecast = FallingRiskForecast(counted, risk_quantile=0.95)
    with pytest.raises(InvalidModelError, match="no cpt_counts"):
        forecast.swap(paper_model())
    assert forecast.model is counted  # a refused model is not swapped in
