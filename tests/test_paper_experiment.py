"""scripts/paper_experiment.py: where the cushions, steps and bumps lie, and how the runs are summed up."""

import numpy as np
import pandas as pd
import pytest

from robot.sim.course import load_course
from robot.sim.terrain import Bumps, RoughGround, Steps

from script_modules import load_script


@pytest.fixture(scope="module")
def script():
    return load_script("scripts/paper_experiment.py")


def test_the_spans_are_where_the_course_files_lay_them(script):
    course = load_course("paper_experiment")  # flat 0.3, cushions 0.6, flat 0.6, steps 0.3 + 0.3, flat 0.4
    assert np.ravel(script.segment_spans_m(course, RoughGround)) == pytest.approx([0.3, 0.9])
    assert np.ravel(script.segment_spans_m(course, Steps)) == pytest.approx([1.5, 2.1])
    bumps = script.segment_spans_m(load_course("paper_simulation"), Bumps)  # at 0.5 + 0.5 and 0.5 + 1.5, 0.5 across
    assert np.ravel(bumps) == pytest.approx([0.75, 1.25, 1.75, 2.25])


def test_gaits_over_names_the_gaits_used_there_only(script):
    log = pd.DataFrame({"cog_x_m": [0.1, 0.35, 0.5, 0.95, 1.6], "gait": ["biped", "biped", "quadruped", "biped",
                                                                          "quadruped"]})
    assert script.gaits_over(log, [(0.3, 0.9)]) == "biped+quadruped"
    assert script.gaits_over(log, [(1.5, 2.1)]) == "quadruped"
    assert script.gaits_over(log, [(3.0, 4.0)]) == "-"


def test_the_cases_are_compared_on_the_seeds_both_finish(script):
    def run(case, seed, outcome, time_s, cushions="biped", steps="quadruped"):
        return {"case": case, "seed": seed, "outcome": outcome, "time_s": time_s, "gait_on_cushions": cushions,
                "gait_on_steps": steps}

    runs = [run("A", 0, "goal", 80.0, "quadruped"), run("A", 1, "fall", 20.0, "quadruped"), run("A", 2, "goal", 90.0),
            run("B", 0, "goal", 100.0), run("B", 1, "goal", 300.0), run("B", 2, "fall", 50.0)]
    a, b = script.runs_summary(runs, "case")
    time_key = "mean time on the 1 seeds all finish [s]"  # seed 0 only: A fell on 1, B on 2
    assert (a["falls"], a["goals"], a[time_key]) == (1, 2, 80.0)
    assert (b["falls"], b["goals"], b[time_key]) == (1, 2, 100.0)
    assert a["biped on cushions, quadruped on steps"] == 1 and b["biped on cushions, quadruped on steps"] == 3


def test_models_are_compared_on_the_seeds_every_model_finishes(script):
    runs = [{"model": model, "seed": seed, "outcome": outcome, "time_s": time_s, "gait_on_cushions": "biped",
             "gait_on_steps": "biped"}
            for model, seed, outcome, time_s in [("learned", 0, "goal", 60.0), ("learned", 1, "goal", 70.0),
                                                 ("hand-set", 0, "goal", 90.0), ("hand-set", 1, "goal", 80.0),
                                                 ("third", 0, "fall", 10.0), ("third", 1, "goal", 50.0)]]
    summary = script.runs_summary(runs, "model")
    assert [row["model"] for row in summary] == ["learned", "hand-set", "third"]  # in the order run
    assert [row["mean time on the 1 seeds all finish [s]"] for row in summary] == [70.0, 80.0, 50.0]
    assert [row["falls"] for row in summary] == [0, 0, 1]
