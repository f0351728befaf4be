"""Falling Risk: compiled evaluator against pgmpy VariableElimination, same inputs.

Prints microseconds per control cycle (every gait x 17 horizon steps, one
call, input validation included) for both, their ratio, the largest
difference between them, and rows per second on a batch of 1,000,000
measurement rows (a row is one measurement vector, evaluated for every gait).
On the shipped learned model it also times the credible interval of S for
one control cycle (:meth:`falling_risk.FallingRiskModel.risk_interval_batch`,
1000 posterior draws) and the pessimistic bound the locomotion layer can
decide on, against that model's mean risk in the same run, and the one-off
build of its posterior draws. The last line is JSON.

Measurements are drawn from the paper's own model of them, eq. 1: x_i is
Gaussian with sigma_i = x_imax / 2 (the biped's, the tighter gait). The cost
of erf depends on its argument (beyond 1 it takes a slower branch), so the
batch is also timed on "wide" readings, uniform in [0, 1.5 x_max], where half
of the arguments are beyond 1.

Run: ``python benchmarks/risk.py``
"""

import json

import numpy as np
from timing import per_call_s  # benchmarks/ is on the path when a script runs

from falling_risk import default_model, paper_model
from falling_risk.posterior import RiskPosterior
from falling_risk.reference import ReferenceInference

HORIZON_STEPS = 17  # n = 0..N with Table I's N = 16
BATCH_ROWS = 1_000_000


def measurements(rng, n_rows, model):
    """Readings drawn from eq. 1 with the biped's sigma = x_max / 2."""
    return rng.normal(0, 1, (n_rows, len(model.structure.measured))) * model.limits.sigma("biped")


def wide_measurements(rng, n_rows, model):
    """Readings uniform in [0, 1.5 x_max] of the biped."""
    return rng.uniform(0, 1.5, (n_rows, 6)) * np.array(model.limits.x_max["biped"])


def main():
    model = paper_model()
    rng = np.random.default_rng(0)
    cycle = measurements(rng, HORIZON_STEPS, model)
    reference = ReferenceInference(model)

    per_call_s(lambda: model.risk_batch(cycle), 1000, 1)  # warm up
    compiled_s = per_call_s(lambda: model.risk_batch(cycle), 2000, 15)
    pgmpy_s = per_call_s(lambda: reference.risk(cycle), 1, 5)
    max_diff = float(np.abs(model.risk_batch(cycle) - reference.risk(cycle)).max())

    batch = measurements(rng, BATCH_ROWS, model)
    model.risk_batch(batch[:100_000])  # warm up
    batch_s = per_call_s(lambda: model.risk_batch(batch), 1, 5)
    one_thread_s = per_call_s(lambda: model.evaluator.risk(batch, threads=1), 1, 5)
    wide = wide_measurements(rng, BATCH_ROWS, model)
    wide_s = per_call_s(lambda: model.risk_batch(wide), 1, 5)

    learned = default_model()
    learned_cycle = measurements(rng, HORIZON_STEPS, learned)
    posterior_s = per_call_s(lambda: RiskPosterior(learned.structure, learned.gaits, learned.cpt_counts), 1, 5)
    learned_mean_s = per_call_s(lambda: learned.risk_batch(learned_cycle), 2000, 15)
    interval_s = per_call_s(lambda: learned.risk_interval_batch(learned_cycle), 200, 15)
    bound_s = per_call_s(lambda: learned.risk_bound_batch(learned_cycle, 0.95), 200, 15)

    figures = {
        "control_cycle_us": round(compiled_s * 1e6, 2),
        "pgmpy_control_cycle_us": round(pgmpy_s * 1e6, 1),
        "speedup_vs_pgmpy": round(pgmpy_s / compiled_s),
        "max_abs_diff_vs_pgmpy": max_diff,
        "batch_rows_per_s": round(BATCH_ROWS / batch_s),
        "batch_rows_per_s_1_thread": round(BATCH_ROWS / one_thread_s),
        "batch_rows_per_s_wide": round(BATCH_ROWS / wide_s),
        "interval_control_cycle_us": round(interval_s * 1e6, 1),
        "bound_control_cycle_us": round(bound_s * 1e6, 1),
        "learned_control_cycle_us": round(learned_mean_s * 1e6, 2),
        "interval_to_mean_ratio": round(interval_s / learned_mean_s, 1),
        "posterior_build_ms": round(posterior_s * 1e3, 1),
        "gaits": len(model.gaits),
        "horizon_steps": HORIZON_STEPS,
    }
    print(f"control cycle ({len(model.gaits)} gaits x {HORIZON_STEPS} steps): "
          f"compiled {figures['control_cycle_us']} us, pgmpy VE {figures['pgmpy_control_cycle_us']} us, "
          f"{figures['speedup_vs_pgmpy']}x; max |difference| {max_diff:.1e}")
    print(f"batch of {BATCH_ROWS:,} rows: {figures['batch_rows_per_s']:,} rows/s "
          f"({figures['batch_rows_per_s_1_thread']:,} on one thread, "
          f"{figures['batch_rows_per_s_wide']:,} on wide readings)")
    print(f"learned model, one control cycle: mean {figures['learned_control_cycle_us']} us, 90 % interval "
          f"{figures['interval_control_cycle_us']} us ({figures['interval_to_mean_ratio']}x), bound "
          f"{figures['bound_control_cycle_us']} us; posterior draws built in {figures['posterior_build_ms']} ms")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
