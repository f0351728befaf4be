"""CPT learning: the count-based estimator against pgmpy's, same rows, same prior.

Draws 1,000,000 complete rows (seeded) from the paper's model (Fig. 4,
hand-set CPTs) with pgmpy's own sampler, as a training table would hold
them: X1..X6, Y1..Y3 and Z as 0/1 integers, the gait as a categorical.
Times ``learning.cpt.CPTEstimator.fit`` and pgmpy's
``DiscreteBayesianEstimator.fit`` with the same BDeu prior (equivalent
sample size 5, pgmpy's default) on them, checks that every CPT agrees, and
adds two figures for other inputs: the gait as plain strings, and one
1,000-row batch added by ``partial_fit`` (the online case). Times are
medians of repeated runs (``benchmarks/timing.py``). The last line is JSON.

Run: ``python benchmarks/learning.py``
"""

import json
import sys
from pathlib import Path

import numpy as np
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteBayesianEstimator
from timing import per_call_s  # benchmarks/ is on the path when a script runs

# This script is named learning.py too; put the project first so that
# `learning` is the package, not this file.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from falling_risk import paper_model
from falling_risk.network import conditional_true, node_states
from learning.cpt import CPTEstimator

ROWS = 1_000_000
SEED = 0
EQUIVALENT_SAMPLE_SIZE = 5.0


def training_rows(model, n_rows, seed):
    """Complete rows drawn from ``model``: binary nodes as 0/1 integers, the gait categorical."""
    rows = model.network.simulate(n_rows, seed=seed, show_progress=False)
    return rows.astype({n: "int64" for n in rows.columns if n != model.structure.gait})


def pgmpy_fit(structure, gaits, rows):
    """pgmpy's BDeu fit of ``rows``, as a network (to read its CPTs back)."""
    state_names = {n: [0, 1] for n in structure.nodes} | {structure.gait: list(gaits)}
    estimator = DiscreteBayesianEstimator(
        state_names=state_names, prior_type="BDeu", equivalent_sample_size=EQUIVALENT_SAMPLE_SIZE
    )
    network = DiscreteBayesianNetwork(structure.edges())
    network.add_cpds(*estimator.fit(DiscreteBayesianNetwork(structure.edges()), rows).parameters_)
    return network


def main():
    model = paper_model()
    structure, gaits = model.structure, model.gaits
    rows = training_rows(model, ROWS, SEED)
    estimator = CPTEstimator(structure, model.limits, prior="bdeu", equivalent_sample_size=EQUIVALENT_SAMPLE_SIZE)

    estimator.fit(rows.iloc[:10_000])  # warm up
    fit_s = per_call_s(lambda: estimator.fit(rows), 1, 7)
    pgmpy_s = per_call_s(lambda: pgmpy_fit(structure, gaits, rows), 1, 3)

    estimator.fit(rows)
    reference = pgmpy_fit(structure, gaits, rows)
    states = node_states(structure, gaits)
    max_diff = max(
        float(np.abs(estimator.cpt(n)[..., 1] - conditional_true(reference, n, structure.parents_of(n), states)).max())
        for n in structure.nodes
    )
    if not max_diff <= 1e-12:
        raise SystemExit(f"CPTs differ from pgmpy's by {max_diff:.3g}")

    as_strings = rows.astype({structure.gait: str})
    strings_s = per_call_s(lambda: estimator.fit(as_strings), 1, 5)
    batch = rows.iloc[:1000].copy()
    batch_s = per_call_s(lambda: estimator.partial_fit(batch), 100, 5)

    figures = {
        "fit_1m_rows_s": round(fit_s, 4),
        "pgmpy_fit_1m_rows_s": round(pgmpy_s, 3),
        "speedup_vs_pgmpy": round(pgmpy_s / fit_s, 1),
        "max_abs_diff_vs_pgmpy": max_diff,
        "fit_1m_rows_gait_strings_s": round(strings_s, 4),
        "partial_fit_1k_rows_ms": round(batch_s * 1e3, 3),
        "prior": f"bdeu, equivalent sample size {EQUIVALENT_SAMPLE_SIZE:g}",
        "rows": ROWS,
    }
    print(f"fit of {ROWS:,} rows (BDeu, ESS {EQUIVALENT_SAMPLE_SIZE:g}): {fit_s:.4f} s, "
          f"pgmpy {pgmpy_s:.3f} s, {figures['speedup_vs_pgmpy']}x; max |difference| {max_diff:.1e}")
    print(f"gait as strings: {strings_s:.4f} s; one 1,000-row partial_fit: {figures['partial_fit_1k_rows_ms']} ms")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
