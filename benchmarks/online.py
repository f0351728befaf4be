"""Online CPT learning: a streaming update against a refit and pgmpy's ``fit_update``; stepwise EM; the model swap.

Draws complete rows (seeded) from the paper's model (Fig. 4, hand-set CPTs)
with pgmpy's sampler, as ``benchmarks/learning.py`` does, and times:

* ``StreamingCounts.update`` of one 1,000-row batch of state codes (the
  offline counts of 20,000 earlier rows as its prior), checking that 20
  such batches give the CPTs of one refit of the same rows to 1e-12, with
  and without forgetting (lambda = 0.9995, the refit weighing each row by
  lambda to its age);
* the baselines on the same batch: that refit (``CPTEstimator.fit`` of all
  40,000 rows) and pgmpy's ``DiscreteBayesianNetwork.fit_update`` of a
  network fitted on the 20,000 earlier rows, with its largest difference
  from the refit;
* ``OnlineEM.step`` on 1,000 observed rows (readings, gait, Z; the factors latent);
* the model swap: counts to a :class:`FallingRiskModel` (a pgmpy network and
  its compiled evaluator) and into the forecast, against the 20 ms control period;
  for a forecast on the credible bound (``risk_quantile``) the swap also draws the
  new model's posterior, before the one assignment: the learner's thread pays it,
  not the control loop.

Times are medians of repeated runs (``benchmarks/timing.py``). The last line is JSON.

Run: ``python benchmarks/online.py``
"""

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteMLE
from timing import per_call_s  # benchmarks/ is on the path when a script runs

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # `learning` the package, not benchmarks/learning.py

from falling_risk import paper_model
from falling_risk.network import conditional_true, node_states
from learning.cpt import CPTEstimator
from learning.online.counts import StreamingCounts
from learning.online.em import OnlineEM
from robot.locomotion.forecast import FallingRiskForecast

OFFLINE_ROWS, BATCH_ROWS, BATCHES, SEED = 20_000, 1_000, 20, 0
FORGETTING = 0.9995
CONTROL_PERIOD_S = 0.02


def complete_rows(model, n_rows, seed):
    rows = model.network.simulate(n_rows, seed=seed, show_progress=False)
    return rows.astype({n: "int64" for n in rows.columns if n != model.structure.gait})


def largest_difference(p_true, network, structure, states):
    return max(float(np.abs(p_true[node] - conditional_true(network, node, structure.parents_of(node), states)).max())
               for node in p_true)


def streamed_against_refit(model, rows, forgetting):
    """The largest CPT difference between streaming the batches after the offline rows and one refit."""
    structure = model.structure
    offline = CPTEstimator(structure, model.limits, prior="ml").fit(rows.iloc[:OFFLINE_ROWS])
    prior = {node: offline.counts_[node] for node in (*structure.factors, structure.fall)}
    counts = StreamingCounts(structure, model.gaits, prior=prior, forgetting=forgetting)
    states = counts.encode(rows.iloc[OFFLINE_ROWS:])
    for start in range(0, len(states), BATCH_ROWS):
        counts.update(states[start:start + BATCH_ROWS])
    ages = np.arange(len(states) - 1, -1, -1, dtype=float)
    weights = np.concatenate([np.ones(OFFLINE_ROWS), forgetting**ages])  # the prior is not forgotten
    refit = CPTEstimator(structure, model.limits, prior="ml").fit(rows, weights)
    return max(float(np.abs(counts.p_true()[n] - refit.p_true()[n]).max()) for n in counts.fitted), counts


def observed_rows(model, n_rows, seed):
    """Readings, a gait and a Z drawn from the model's own risk: what the robot observes online."""
    rng = np.random.default_rng(seed)
    x = np.abs(rng.normal(0.0, 1.0, (n_rows, 6))) * model.limits.as_array().mean(axis=0) * 0.6
    gait = rng.choice(model.gaits, n_rows)
    risk = model.risk_batch(x)[np.arange(n_rows), [model.gaits.index(g) for g in gait]]
    return pd.DataFrame(x, columns=list(model.structure.measured)).assign(gait=gait, Z=(rng.random(n_rows) < risk))


def main():
    model = paper_model()
    structure, states = model.structure, node_states(model.structure, model.gaits)
    rows = complete_rows(model, OFFLINE_ROWS + BATCHES * BATCH_ROWS, SEED)

    diff, counts = streamed_against_refit(model, rows, 1.0)
    diff_forgetting, _ = streamed_against_refit(model, rows, FORGETTING)
    if not max(diff, diff_forgetting) <= 1e-12:
        raise SystemExit(f"streamed CPTs differ from a refit by {max(diff, diff_forgetting):.3g}")
    batch = counts.encode(rows.iloc[-BATCH_ROWS:])
    update_s = per_call_s(lambda: counts.update(batch), 200, 7)
    forgetting = StreamingCounts(structure, model.gaits, forgetting=FORGETTING)
    update_forgetting_s = per_call_s(lambda: forgetting.update(batch), 200, 7)

    refit = CPTEstimator(structure, model.limits, prior="ml")
    refit_s = per_call_s(lambda: refit.fit(rows), 1, 5)

    edges = structure.edges()
    earlier, new = rows.iloc[:-BATCH_ROWS], rows.iloc[-BATCH_ROWS:]
    state_names = {n: [0, 1] for n in structure.nodes} | {structure.gait: list(model.gaits)}

    def pgmpy_network():
        network = DiscreteBayesianNetwork(edges)
        network.add_cpds(*DiscreteMLE(state_names=state_names).fit(DiscreteBayesianNetwork(edges), earlier).parameters_)
        return network

    networks = iter([pgmpy_network() for _ in range(5)])
    pgmpy_s = per_call_s(lambda: next(networks).fit_update(new, n_prev_samples=len(earlier)), 1, 5)
    updated = pgmpy_network()
    updated.fit_update(new, n_prev_samples=len(earlier))
    exact = CPTEstimator(structure, model.limits, prior="ml").fit(rows).p_true()
    pgmpy_diff = largest_difference(exact, updated, structure, states)

    learner = OnlineEM(model, prior_rows=100.0)
    observed = observed_rows(model, BATCH_ROWS, SEED)
    em_step_s = per_call_s(lambda: learner.step(observed), 5, 5)

    forecast = FallingRiskForecast(model)
    swap_s = per_call_s(lambda: forecast.swap(counts.model(model.limits)), 10, 5)
    pessimistic = FallingRiskForecast(counts.model(model.limits), risk_quantile=0.95)
    bound_swap_s = per_call_s(lambda: pessimistic.swap(counts.model(model.limits)), 3, 5)

    figures = {
        "update_1k_rows_us": round(update_s * 1e6, 1),
        "update_1k_rows_forgetting_us": round(update_forgetting_s * 1e6, 1),
        "max_abs_diff_vs_refit": max(diff, diff_forgetting),
        "refit_ms": round(refit_s * 1e3, 2),
        "speedup_vs_refit": round(refit_s / update_s, 1),
        "pgmpy_fit_update_ms": round(pgmpy_s * 1e3, 2),
        "speedup_vs_pgmpy_fit_update": round(pgmpy_s / update_s, 1),
        "pgmpy_fit_update_max_abs_diff_vs_refit": round(pgmpy_diff, 6),
        "em_step_1k_rows_ms": round(em_step_s * 1e3, 2),
        "model_swap_ms": round(swap_s * 1e3, 2),
        "model_swap_share_of_control_period": round(swap_s / CONTROL_PERIOD_S, 3),
        "bound_model_swap_ms": round(bound_swap_s * 1e3, 1),
        "rows": len(rows),
    }
    print(f"update of {BATCH_ROWS:,} rows: {figures['update_1k_rows_us']} us "
          f"({figures['update_1k_rows_forgetting_us']} us forgetting); a refit of {len(rows):,} rows "
          f"{figures['refit_ms']} ms; pgmpy fit_update {figures['pgmpy_fit_update_ms']} ms, "
          f"off the refit by up to {pgmpy_diff:.2g} (ours {max(diff, diff_forgetting):.1e})")
    print(f"one online EM step on {BATCH_ROWS:,} rows: {figures['em_step_1k_rows_ms']} ms; model swap "
          f"{figures['model_swap_ms']} ms ({figures['model_swap_share_of_control_period']:.1%} of a 20 ms period); "
          f"{figures['bound_model_swap_ms']} ms for a forecast on the credible bound (its posterior draws)")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
