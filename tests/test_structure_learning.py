"""Structure learning within the core's layers, and structures compared on held-out rows."""

import numpy as np
import pytest
from learning_data import MODEL, STRUCTURE, flat_model, sampled_rows

from falling_risk import NetworkStructure
from learning.base import InvalidTrainingDataError, most_probable_states
from learning.em import SoftEvidenceEM
from learning.structure import StructureSearch, allowed_edges


@pytest.fixture(scope="module")
def rows():
    return sampled_rows(20000, seed=11)


def test_rows_drawn_from_the_paper_network_give_back_its_structure(rows):
    search = StructureSearch(MODEL.limits)
    assert search.fit(rows) is search and search.structure_ == STRUCTURE


def test_on_noise_the_structure_still_keeps_the_layers():
    noise = sampled_rows(3000, seed=12).sample(frac=1.0, random_state=0)
    noise[["Y1", "Y2", "Y3", "Z"]] = np.random.default_rng(0).integers(0, 2, (len(noise), 4))
    edges = set(StructureSearch(MODEL.limits).fit(noise).structure_.edges())
    assert ("gait", "Z") in edges and edges <= allowed_edges(STRUCTURE.measured, STRUCTURE.factors)


def test_rows_without_a_factor_are_refused_by_name(rows):
    with pytest.raises(InvalidTrainingDataError, match=r"missing column\(s\) \['Y2'\]"):
        StructureSearch(MODEL.limits).fit(rows.drop(columns="Y2"))


def test_held_out_the_true_structure_scores_above_a_wrong_one(rows):
    train, test = rows.iloc[:15000], rows.iloc[15000:]
    wrong = NetworkStructure(measured=STRUCTURE.measured, factors=STRUCTURE.factors,
                             parents={"Y1": ("X5", "X6"), "Y2": ("X1", "X2"), "Y3": ("X3", "X4"),
                                      "Z": ("Y1", "Y2", "Y3", "gait")})
    scores = {name: SoftEvidenceEM(flat_model(structure), max_iterations=20).fit(train).score(test)
              for name, structure in (("true", STRUCTURE), ("wrong", wrong))}
    assert scores["true"] > scores["wrong"] + 0.05


def test_a_reading_becomes_its_most_probable_state():
    one = sampled_rows(5, seed=1).assign(X1=[0.0, 0.01, 0.02, 0.03, 1.0], gait="biped")
    sigma = MODEL.limits.sigma("biped")[0]
    assert most_probable_states(one, MODEL.limits)["X1"].tolist() == [int(x > 0.674 * sigma)
                                                                      for x in (0.0, 0.01, 0.02, 0.03, 1.0)]
