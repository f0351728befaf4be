"""Random layered structures, CPTs and measurements for property tests."""

import numpy as np
from falling_risk import FallingRiskModel, GaitLimits, Measurement, NetworkStructure


def random_structure(rng: np.random.Generator, paper_structure: bool = False):
    """A random structure (within the layering), its gaits and limits."""
    if paper_structure:
        structure = NetworkStructure.paper()
        gaits = ("biped", "quadruped")
    else:
        n_x, n_y = int(rng.integers(1, 7)), int(rng.integers(1, 5))
        xs = tuple(f"X{i + 1}" for i in range(n_x))
        ys = tuple(f"Y{i + 1}" for i in range(n_y))
        gaits = tuple(f"gait{i}" for i in range(int(rng.integers(1, 4))))
        parents = {}
        for y in ys:
            chosen = [x for x in xs if rng.random() < 0.4]
            parents[y] = (*chosen, "gait") if rng.random() < 0.3 else tuple(chosen)
        fall = [y for y in ys if rng.random() < 0.7] or [ys[0]]
        parents["Z"] = (*fall, "gait") if rng.random() < 0.8 else tuple(fall)
        structure = NetworkStructure(measured=xs, factors=ys, parents=parents)
    measurements = tuple(Measurement(x, f"quantity {x}", "m") for x in structure.measured)
    limits = GaitLimits(
        measurements, {g: tuple(rng.uniform(0.01, 1.0, len(measurements))) for g in gaits}
    )
    return structure, limits


def random_model(seed: int, paper_structure: bool = False) -> FallingRiskModel:
    """A model with random structure (within the layering), gaits, limits and CPTs."""
    rng = np.random.default_rng(seed)
    structure, limits = random_structure(rng, paper_structure)
    gaits = limits.gaits
    cards = {**{n: 2 for n in structure.nodes}, structure.gait: len(gaits)}
    p_true = {}
    for node in (*structure.factors, structure.fall):
        shape = tuple(cards[p] for p in structure.parents_of(node))
        table = rng.random(shape)
        table[rng.random(shape) < 0.1] = 0.0  # deterministic entries too
        table[rng.random(shape) < 0.1] = 1.0
        p_true[node] = table
    return FallingRiskModel.from_tables(structure, limits, p_true, cpt_source="random")


def random_measurements(seed: int, model: FallingRiskModel, n_rows: int) -> np.ndarray:
    """Readings around the x_max scale, exact zeros and large values included."""
    rng = np.random.default_rng(seed)
    scale = model.limits.as_array().max(axis=0)
    x = rng.normal(0.0, 1.0, (n_rows, len(scale))) * scale
    x[rng.random(x.shape) < 0.1] = 0.0
    x[rng.random(x.shape) < 0.05] *= 100.0
    return x
