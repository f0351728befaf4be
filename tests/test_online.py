"""Online learning: streaming counts against a refit, stepwise EM, delayed labels, checkpoints, the model swap."""

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.metrics import roc_auc_score

from falling_risk import GaitLimits, Measurement, NetworkStructure, load_model, paper_model, save_model
from falling_risk.errors import InvalidModelError
from falling_risk.network import conditional_true, node_states
from learning.base import InvalidTrainingDataError, most_probable_states
from learning.cpt import CPTEstimator
from learning.em import SoftEvidenceEM
from learning.online.baselines import OnlineLogistic, PgmpyFitUpdate, prequential_risks
from learning.online.checkpoint import load_counts, save_counts
from learning.online.counts import StreamingCounts
from learning.online.em import PRIOR_ROWS, OnlineEM
from learning.online.labels import DelayedLabels
from learning.online.runs import UNIFORM_TILT, OnlineLearningPolicy, online_runs, start_model
from robot.episode.policy import Decision, DecisionPoint
from robot.episode.runner import Episode
from robot.locomotion.forecast import FallingRiskForecast

MODEL = paper_model()
STRUCTURE = MODEL.structure
MEASURED = STRUCTURE.measured


@pytest.fixture(scope="module")
def complete_rows():
    rows = MODEL.network.simulate(3000, seed=5, show_progress=False)
    return rows.astype({n: "int64" for n in rows.columns if n != STRUCTURE.gait})


def random_prior(seed):
    rng = np.random.default_rng(seed)
    counts = StreamingCounts(STRUCTURE, MODEL.gaits)
    return {node: rng.uniform(0.0, 3.0, table.shape) for node, table in counts.counts.items()}


def refit_p_true(rows, prior, weights=None):
    """Pr(node = 1 | parents) of one batch fit of ``rows`` with the same pseudo-counts."""
    refit = CPTEstimator(STRUCTURE, MODEL.limits, prior="dirichlet", pseudo_counts=prior).fit(rows, weights)
    return refit.p_true()


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(0, 3000), max_size=6), forgetting=st.sampled_from([1.0, 0.999, 0.99]),
       seed=st.integers(0, 10))
def test_counts_in_batches_equal_a_refit(complete_rows, cuts, forgetting, seed):
    prior = random_prior(seed)
    counts = StreamingCounts(STRUCTURE, MODEL.gaits, prior=prior, forgetting=forgetting)
    states = counts.encode(complete_rows)
    bounds = [0, *sorted(cuts), len(states)]
    for start, stop in zip(bounds[:-1], bounds[1:]):
        counts.update(states[start:stop])
    ages = np.arange(len(states) - 1, -1, -1, dtype=float)  # a row a rows old weighs forgetting**a
    expected = refit_p_true(complete_rows, prior, forgetting**ages)
    for node in counts.fitted:
        np.testing.assert_allclose(counts.p_true()[node], expected[node], rtol=0, atol=1e-12)
    assert counts.n_rows == pytest.approx((forgetting**ages).sum(), rel=1e-12)


def test_weighted_rows_count_as_their_weight(complete_rows):
    counts = StreamingCounts(STRUCTURE, MODEL.gaits)
    weights = np.random.default_rng(0).uniform(0, 2, len(complete_rows))
    counts.update(counts.encode(complete_rows), weights)
    refit = CPTEstimator(STRUCTURE, MODEL.limits, prior="ml").fit(complete_rows, weights)
    for node in counts.fitted:
        np.testing.assert_allclose(counts.counts[node], refit.counts_[node], rtol=0, atol=1e-9)


def test_forgetting_returns_an_unseen_column_to_the_prior(complete_rows):
    prior = {"Z": np.full((2, 2, 2, 2, 2), 5.0)}  # Pr(Z = 1 | ...) = 0.5 a priori
    counts = StreamingCounts(STRUCTURE, MODEL.gaits, prior=prior, forgetting=0.99)
    states = counts.encode(complete_rows)
    z, gait = STRUCTURE.nodes.index("Z"), STRUCTURE.nodes.index("gait")
    falls = states[states[:, z] == 1][:50]
    counts.update(falls)
    column = tuple(falls[0, [STRUCTURE.nodes.index(y) for y in ("Y1", "Y2", "Y3")]]) + (falls[0, gait],)
    assert counts.p_true()["Z"][column] > 0.6
    others = states[(states[:, gait] != falls[0, gait])]  # rows of the other gait: that column never seen again
    counts.update(others[:1000])
    assert counts.p_true()["Z"][column] == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("bad, message", [
    (lambda s: s[:, :5], "expected shape"),
    (lambda s: s.astype(float), "integer state codes"),
    (lambda s: np.where(np.arange(s.shape[1]) == 10, 2, s), "'gait'"),
    (lambda s: np.where(np.arange(s.shape[1]) == 0, -1, s), "'X1'"),
])
def test_bad_states_are_refused_and_nothing_is_counted(complete_rows, bad, message):
    counts = StreamingCounts(STRUCTURE, MODEL.gaits)
    states = counts.encode(complete_rows)
    counts.update(states[:100])
    before = {node: table.copy() for node, table in counts.counts.items()}
    with pytest.raises(InvalidTrainingDataError, match=message):
        counts.update(bad(states[100:200]))
    with pytest.raises(InvalidTrainingDataError, match="weights"):
        counts.update(states[100:200], np.full(100, np.nan))
    assert all(np.array_equal(before[node], counts.counts[node]) for node in counts.fitted)
    assert counts.n_rows == 100


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="forgetting"):
        StreamingCounts(STRUCTURE, MODEL.gaits, forgetting=0.0)
    with pytest.raises(ValueError, match="prior of 'Z'"):
        StreamingCounts(STRUCTURE, MODEL.gaits, prior={"Z": np.ones(3)})
    with pytest.raises(ValueError, match="not fitted nodes"):
        StreamingCounts(STRUCTURE, MODEL.gaits, prior={"X1": np.ones(2)})
    with pytest.raises(ValueError, match="prior_rows"):
        OnlineEM(MODEL, prior_rows=0.0)


# --- stepwise EM --------------------------------------------------------------------------------------
def observed_rows(model, n_rows, seed):
    """Readings drawn at random, a gait, and Z drawn from ``model``'s own risk of them: what a robot observes."""
    rng = np.random.default_rng(seed)
    x = np.abs(rng.normal(0.0, 1.0, (n_rows, len(MEASURED)))) * model.limits.as_array().mean(axis=0) * 0.6
    gait = rng.choice(model.gaits, n_rows)
    risk = model.risk_batch(x)[np.arange(n_rows), [model.gaits.index(g) for g in gait]]
    table = pd.DataFrame(x, columns=list(MEASURED)).assign(gait=gait, Z=(rng.random(n_rows) < risk).astype(int))
    return table


def test_a_first_step_is_one_iteration_of_batch_em():
    rows = observed_rows(MODEL, 800, seed=1)
    learner = OnlineEM(MODEL, prior_rows=20.0)
    learner.step(rows)
    batch = SoftEvidenceEM(MODEL, prior="dirichlet", pseudo_counts=learner.counts.prior, max_iterations=1).fit(rows)
    states = node_states(STRUCTURE, MODEL.gaits)
    for node in learner.counts.fitted:
        expected = conditional_true(batch.model_.network, node, STRUCTURE.parents_of(node), states)
        np.testing.assert_allclose(learner.counts.p_true()[node], expected, rtol=0, atol=1e-12)


def shifted_model():
    """The paper's model with its fall table moved: the world the learner must find."""
    states = node_states(STRUCTURE, MODEL.gaits)
    p = {node: conditional_true(MODEL.network, node, STRUCTURE.parents_of(node), states)
         for node in (*STRUCTURE.factors, STRUCTURE.fall)}
    p["Z"] = np.clip(p["Z"] * 0.4 + 0.05, 0.0, 1.0)
    return type(MODEL).from_tables(STRUCTURE, MODEL.limits, p, cpt_source="test world")


def test_stepwise_em_moves_towards_the_world_it_observes():
    world = shifted_model()
    held_out = observed_rows(world, 4000, seed=99)
    learner = OnlineEM(MODEL, prior_rows=20.0)
    start_score = SoftEvidenceEM(MODEL, max_iterations=0).fit(held_out.iloc[:10]).score(held_out)
    for batch in range(10):
        learner.step(observed_rows(world, 500, seed=batch))
    scored = SoftEvidenceEM(learner.model, max_iterations=0).fit(held_out.iloc[:10])
    world_score = SoftEvidenceEM(world, max_iterations=0).fit(held_out.iloc[:10]).score(held_out)
    assert start_score < scored.score(held_out) <= world_score + 0.01
    assert scored.score(held_out) - start_score > 0.5 * (world_score - start_score)
    assert len(learner.log_likelihood) == 10 and learner.log_likelihood[-1] > learner.log_likelihood[0]


def test_the_learned_models_mean_what_the_start_model_means():
    start = paper_model()
    start.fall_horizon, start.stability_demand = "step", 0.1
    start.typical_readings = {"biped": [0.02, 0.004, 0.004, 0.06, 0.0, 0.007], "quadruped": [0.017] * 6}
    learner = OnlineEM(start)
    learner.step(observed_rows(MODEL, 50, seed=4))
    resumed = OnlineEM.resume(learner.counts, start, learner.log_likelihood)
    for model in (learner.model, resumed.model):
        assert model.meaning == start.meaning and model.stability_demand == 0.1
    assert resumed.model.risk([0.01] * 6) == pytest.approx(learner.model.risk([0.01] * 6), abs=1e-15)


def test_a_start_with_counts_is_its_own_prior_and_an_online_model_goes_on_from_its_counts(tmp_path):
    start = OnlineEM(MODEL, prior_rows=20.0)
    start.step(observed_rows(MODEL, 400, seed=6))
    saved = start.model  # carries its counts plus its prior
    for node in start.counts.fitted:
        np.testing.assert_array_equal(saved.cpt_counts[node], start.counts.counts[node] + start.counts.prior[node])
    save_model(saved, tmp_path / "m")
    from_file = OnlineEM(load_model(tmp_path / "m"))  # prior_rows None: the file's counts
    for node in start.counts.fitted:
        np.testing.assert_array_equal(from_file.counts.prior[node], saved.cpt_counts[node])
    more = observed_rows(MODEL, 300, seed=7)
    start.step(more)
    from_file.step(more)  # the same step as the learner that wrote the file
    for node in start.counts.fitted:
        np.testing.assert_allclose(from_file.counts.p_true()[node], start.counts.p_true()[node], rtol=0, atol=1e-12)
    assert OnlineEM(MODEL).counts.prior["Z"].sum(axis=-1) == pytest.approx(100.0)  # no counts: 100 rows a column


def test_a_table_column_seen_in_few_rows_moves_further_than_one_seen_in_many():
    tables = OnlineEM(MODEL).counts.p_true()
    world = observed_rows(shifted_model(), 500, seed=8)
    moved = []
    for rows_per_column in (10.0, 1000.0):
        start = paper_model()
        start.cpt_counts = {node: np.stack([1 - p, p], axis=-1) * rows_per_column for node, p in tables.items()}
        learner = OnlineEM(start)
        learner.step(world)
        moved.append(np.abs(learner.counts.p_true()["Z"] - tables["Z"]).max())
    assert moved[0] > 10 * moved[1]


def test_a_nan_reading_is_refused_by_name_and_not_counted():
    learner = OnlineEM(MODEL)
    rows = observed_rows(MODEL, 20, seed=3)
    rows.loc[7, "X4"] = np.nan
    with pytest.raises(InvalidTrainingDataError, match="'X4'"):
        learner.step(rows)
    assert learner.counts.n_rows == 0 and learner.log_likelihood == []
    x = np.full(6, 0.01)
    assert learner.model.risk_batch(x) == pytest.approx(MODEL.risk_batch(x), abs=1e-12)  # the start's tables
    assert learner.model.cpt_counts["Z"].sum(axis=-1) == pytest.approx(PRIOR_ROWS)  # and the prior as its counts


# --- delayed labels ---------------------------------------------------------------------------------
def test_labels_wait_for_their_horizon_and_a_fall_labels_at_once():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s=1.0)
    for t in np.arange(0.0, 3.0, 0.1):
        labels.add(t, np.full(6, 0.01), "biped")
        labels.advance(t)
    assert labels.waiting == 10  # 2.0 .. 2.9: their horizon is not over
    labels.fall(3.25)
    table = labels.take()
    assert len(table) == 30 and labels.waiting == 0
    assert table.loc[table["time_s"] < 2.25 - 1e-9, "Z"].eq(0).all()
    assert table.loc[table["time_s"] > 2.25 + 1e-9, "Z"].eq(1).all()
    assert labels.counts.falls == int(table["Z"].sum()) and labels.take().empty  # released once only


def test_an_episode_end_drops_what_it_cannot_label_and_counts_it():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s=2.0)
    for t in (0.0, 1.0, 2.0, 3.0):
        labels.add(t, np.zeros(6), "quadruped")
    labels.end(3.5)
    assert labels.take()["time_s"].tolist() == [0.0, 1.0]
    assert labels.counts.dropped_unfinished == 2
    labels.add(0.0, np.zeros(6), "biped")  # the next episode's clock starts again
    assert labels.waiting == 1


def test_bad_rows_are_skipped_and_counted_and_a_full_buffer_drops_the_oldest():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s=10.0, capacity=3)
    assert not labels.add(0.0, [0.0, np.nan, 0, 0, 0, 0], "biped")
    assert not labels.add(0.1, np.zeros(6), "hopping")
    for t in (0.2, 0.3, 0.4, 0.5):
        assert labels.add(t, np.zeros(6), "biped")
    labels.fall(0.6)
    assert labels.take()["time_s"].tolist() == [0.3, 0.4, 0.5]
    counts = labels.counts
    assert (counts.skipped_non_finite, counts.skipped_gait, counts.dropped_full, counts.labelled) == (1, 1, 1, 3)
    with pytest.raises(ValueError, match="readings"):
        labels.add(1.0, np.zeros(5), "biped")
    labels.add(2.0, np.zeros(6), "biped")
    with pytest.raises(ValueError, match="goes back"):
        labels.advance(1.5)


def test_labelled_rows_feed_the_online_learner():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s=0.5)
    for t in np.arange(0.0, 2.0, 0.02):
        labels.add(t, np.full(6, 0.02), "biped")
    labels.fall(2.0)
    learner = OnlineEM(MODEL)
    learner.step(labels.take())
    assert learner.counts.n_rows == pytest.approx(100)


# --- checkpoints and the model swap ---------------------------------------------------------------
def test_a_checkpoint_reads_back_exactly(tmp_path, complete_rows):
    counts = StreamingCounts(STRUCTURE, MODEL.gaits, prior=random_prior(2), forgetting=0.995)
    counts.update(counts.encode(complete_rows))
    loaded = load_counts(save_counts(counts, tmp_path / "counts"))
    assert loaded.forgetting == counts.forgetting and loaded.n_rows == counts.n_rows
    for node in counts.fitted:
        assert np.array_equal(loaded.counts[node], counts.counts[node])
        assert np.array_equal(loaded.prior[node], counts.prior[node])
    loaded.update(loaded.encode(complete_rows[:10]))  # and goes on counting


def test_a_failed_write_leaves_the_last_checkpoint(tmp_path, monkeypatch):
    counts = StreamingCounts(STRUCTURE, MODEL.gaits)
    path = save_counts(counts, tmp_path / "counts")
    before = path.read_bytes()
    counts.n_rows = 5.0

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", crash)
    with pytest.raises(OSError):
        save_counts(counts, path)
    assert path.read_bytes() == before


def test_a_corrupt_checkpoint_is_named(tmp_path):
    counts = StreamingCounts(STRUCTURE, MODEL.gaits)
    path = save_counts(counts, tmp_path / "counts")
    (tmp_path / "cut.npz").write_bytes(path.read_bytes()[:200])
    with pytest.raises(InvalidModelError, match="cut.npz"):
        load_counts(tmp_path / "cut.npz")
    counts.counts["Z"][0, 0, 0, 0, 1] = -1.0
    with pytest.raises(InvalidModelError, match="counts of 'Z'"):
        load_counts(save_counts(counts, tmp_path / "negative"))


def test_the_forecast_swaps_to_a_learned_model_and_refuses_another_layout():
    forecast = FallingRiskForecast(MODEL)
    learner = OnlineEM(MODEL, prior_rows=5.0)
    learner.step(observed_rows(shifted_model(), 500, seed=4))
    before = forecast(np.full((17, 6), 0.02))
    forecast.swap(learner.model)
    assert not np.allclose(forecast(np.full((17, 6), 0.02)), before)
    structure = NetworkStructure(("X1",), ("Y1",), {"Y1": ("X1",), "Z": ("Y1", "gait")})
    other = type(MODEL).from_tables(structure, GaitLimits((Measurement("X1", "x", "m"),), {"biped": (0.05,)}),
                                    {"Y1": np.array([0.1, 0.9]), "Z": np.array([[0.1], [0.8]])}, cpt_source="x")
    with pytest.raises(ValueError, match="gaits"):
        forecast.swap(other)


# --- online-learning runs ---------------------------------------------------------------------------
def test_per_gait_horizons_label_each_row_by_its_own():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s={"biped": 1.0, "quadruped": 2.0})
    labels.add(0.0, np.zeros(6), "quadruped")
    labels.add(0.5, np.zeros(6), "biped")
    labels.fall(1.8)  # past the biped row's horizon (1.5 s), within the crawl row's (2.0 s)
    assert labels.take()[["gait", "Z"]].astype(str).to_numpy().tolist() == [["quadruped", "1"], ["biped", "0"]]
    with pytest.raises(ValueError, match="horizon_s of 'quadruped'"):
        DelayedLabels(MEASURED, MODEL.gaits, horizon_s={"biped": 1.0})


def test_the_uniform_start_knows_only_which_state_means_present():
    uniform = start_model("uniform")
    states = node_states(STRUCTURE, MODEL.gaits)
    y1 = conditional_true(uniform.network, "Y1", STRUCTURE.parents_of("Y1"), states)
    np.testing.assert_allclose(y1, 0.5 + UNIFORM_TILT * np.array([[-1, 0], [0, 1]]))
    z = conditional_true(uniform.network, "Z", STRUCTURE.parents_of("Z"), states)
    assert np.allclose(z[..., 0], z[..., 1]) and z.min() == pytest.approx(0.5 - 1.5 * UNIFORM_TILT)
    with pytest.raises(ValueError, match="start"):
        start_model("random")


class _FixedRowPolicy:
    """Decides the biped at 0.1 m/s on given readings: the layer's interface, without DART."""

    def __init__(self, readings):
        self.readings, self.forecast = readings, FallingRiskForecast(MODEL)

    def decide(self, point):
        return Decision("biped", 0.1, {f"decision_x{i + 1}": v for i, v in enumerate(self.readings)})


def test_the_online_policy_learns_in_batches_and_swaps_the_forecast():

    inner = _FixedRowPolicy(np.full(6, 0.03))
    policy = OnlineLearningPolicy(inner, OnlineEM(MODEL, prior_rows=10.0), DelayedLabels(MEASURED, MODEL.gaits, 1.0),
                                  batch_rows=5)
    for t in range(12):
        assert policy.decide(DecisionPoint(float(t), "biped", 0.1, 0.1 * t, np.zeros(4), None)).gait == "biped"
    assert len(policy.scored) == 2 and inner.forecast.model is policy.learner.model  # 5 + 5 labelled, swapped
    policy.finish(Episode(pd.DataFrame(), {"outcome": "fall", "time_s": 11.5}))
    stream = pd.concat(policy.scored)
    assert len(stream) == 12 and stream["Z"].tolist() == [0] * 11 + [1]
    assert stream["risk"].between(0, 1).all() and policy.learner.counts.n_rows == pytest.approx(12)


def test_the_online_model_has_counts_and_a_bound_that_narrows_as_it_learns():
    learner = OnlineEM(MODEL, prior_rows=2.0)
    pessimistic = FallingRiskForecast(learner.model, risk_quantile=0.95)  # the start model has the prior's counts
    x = np.full((17, 6), 0.01)
    margin = [pessimistic(x) - FallingRiskForecast(learner.model)(x)]
    learner.step(observed_rows(MODEL, 3000, seed=5))
    pessimistic.swap(learner.model)
    margin.append(pessimistic(x) - FallingRiskForecast(learner.model)(x))
    assert (margin[0] >= 0).all() and margin[1].mean() < margin[0].mean() / 2


@pytest.mark.slow
def test_an_online_run_writes_its_results_and_checkpoint(tmp_path):
    runs = online_runs("flat", 1, "hand-set", tmp_path, duration_s=8.0)
    assert runs["outcome"].tolist() == ["timeout"] and runs["rows"].iloc[0] > 0
    stream = pd.read_parquet(tmp_path / "stream.parquet")
    counts = load_counts(tmp_path / "counts.npz")
    assert len(stream) == runs["rows"].iloc[0] == round(counts.n_rows)
    assert {"learning_curve.png", "model.json", "model.bifxml", "summary.json", "runs.csv"} <= {
        p.name for p in tmp_path.iterdir()}


# --- baselines on the same stream -------------------------------------------------------------------
def test_baselines_predict_each_batch_before_learning_it():
    def rows_where_x1_decides(n_rows, seed):  # falls nine times as often where X1 = 1 is the more probable state
        rows = observed_rows(MODEL, n_rows, seed)
        past = most_probable_states(rows, MODEL.limits)["X1"].to_numpy() == 1
        return rows.assign(Z=(np.random.default_rng(seed).random(n_rows) < np.where(past, 0.9, 0.1)).astype(int))

    stream = pd.concat([rows_where_x1_decides(200, s).assign(batch=s) for s in range(15)], ignore_index=True)
    held_out = rows_where_x1_decides(2000, 77)
    for baseline in (PgmpyFitUpdate(MODEL.limits), OnlineLogistic(MODEL.limits)):
        risks = prequential_risks(stream, baseline)
        assert np.all(risks[:200] == 0.5)  # the first batch is predicted before anything is learned
        assert np.all((risks >= 0) & (risks <= 1))
        assert roc_auc_score(stream["Z"][200:], risks[200:]) > 0.75  # and each later one from what came before
        assert roc_auc_score(held_out["Z"], baseline.predict(held_out)) > 0.75


def test_pgmpy_fit_update_predicts_its_own_table():
    baseline = PgmpyFitUpdate(MODEL.limits)
    rows = observed_rows(MODEL, 300, seed=8)
    baseline.learn(rows)
    states = {**{n: ("0", "1") for n in (*MEASURED, "Z")}, "gait": MODEL.gaits}
    table = conditional_true(baseline.network, "Z", baseline.parents, states)
    first = baseline._complete(rows.iloc[:1]).iloc[0]
    index = tuple(int(first[n]) for n in MEASURED) + (MODEL.gaits.index(first["gait"]),)
    assert baseline.predict(rows.iloc[:1])[0] == table[index]


def test_a_time_step_ends_at_the_next_row_and_a_fall_labels_the_step_under_way():
    labels = DelayedLabels(MEASURED, MODEL.gaits, horizon_s=None)
    for t in (0.0, 1.0, 2.0):
        labels.add(t, np.zeros(6), "biped")
    labels.advance(30.0)  # a long transition: the step under way has no end in time
    labels.add(31.0, [np.nan] * 6, "quadruped")  # a decision point ends the step, even with a reading missing
    labels.add(33.0, np.zeros(6), "quadruped")
    labels.fall(40.0)
    assert labels.take()[["time_s", "Z"]].to_numpy().tolist() == [[0.0, 0], [1.0, 0], [2.0, 0], [33.0, 1]]
    labels.add(0.0, np.zeros(6), "biped")
    labels.end(5.0)
    assert labels.counts.dropped_unfinished == 1 and labels.take().empty


@pytest.mark.slow
def test_runs_killed_before_their_checkpoint_resume_with_nothing_lost_or_counted_twice(tmp_path, monkeypatch):
    whole = online_runs("flat", 2, "hand-set", tmp_path / "whole", duration_s=4.0, batch_rows=10)
    import learning.online.runs as runs_module

    saves = []

    def killed_at_the_second(counts, path, state=None):  # the process dies as it checkpoints the second run
        saves.append(state["runs_done"])
        if len(saves) == 2:
            raise KeyboardInterrupt
        return save_counts(counts, path, state)

    monkeypatch.setattr(runs_module, "save_counts", killed_at_the_second)
    with pytest.raises(KeyboardInterrupt):
        online_runs("flat", 2, "hand-set", tmp_path / "killed", duration_s=4.0, batch_rows=10)
    assert len(pd.read_csv(tmp_path / "killed" / "runs.csv")) == 2  # written, but not yet counted
    monkeypatch.undo()
    resumed = online_runs("flat", 2, "hand-set", tmp_path / "killed", duration_s=4.0, batch_rows=10)
    pd.testing.assert_frame_equal(resumed.drop(columns="transitions"), whole.drop(columns="transitions"))
    again, kept = load_counts(tmp_path / "killed" / "counts.npz"), load_counts(tmp_path / "whole" / "counts.npz")
    assert again.n_rows == kept.n_rows > 0
    for node in kept.counts:
        np.testing.assert_allclose(again.counts[node], kept.counts[node], rtol=0, atol=1e-12)
    stream = pd.read_parquet(tmp_path / "killed" / "stream.parquet")
    assert len(stream) == len(pd.read_parquet(tmp_path / "whole" / "stream.parquet")) == round(kept.n_rows)
    with pytest.raises(InvalidModelError, match="other settings.*forgetting"):
        online_runs("flat", 3, "hand-set", tmp_path / "killed", duration_s=4.0, batch_rows=10, forgetting=0.99)
    fewer = online_runs("flat", 1, "hand-set", tmp_path / "killed", duration_s=4.0, batch_rows=10)  # runs none
    assert len(fewer) == 2 and json.loads((tmp_path / "killed" / "summary.json").read_text())["runs"] == 2
