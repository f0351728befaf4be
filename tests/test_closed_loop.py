"""The closed loop in DART: the locomotion layer picks the quadruped because of a step the laser sees."""

import pandas as pd
import pytest

from falling_risk import InvalidModelError, load_model, paper_model
from falling_risk.bundled import DEFAULT_MODEL
from falling_risk.cli import main
from robot.episode import EpisodeConfig, run_episode
from robot.episode.closed_loop import locomotion_policy
from robot.episode.plots import plot_fig10, plot_risk_band
from robot.sim.course import Course
from robot.sim.terrain import Flat, Steps

pytestmark = pytest.mark.slow  # DART episodes

STEP_X_M = 1.2


def walk(course: Course, duration_s: float = 13.0):
    return run_episode(EpisodeConfig(course=course, duration_s=duration_s), locomotion_policy(paper_model()))


@pytest.fixture(scope="module")
def towards_a_step():
    return walk(Course("step_ahead", (Flat(STEP_X_M), Steps((0.05, -0.05), (0.3, 0.3)), Flat(1.0)), goal_m=2.4))


def test_a_step_ahead_makes_the_biped_hand_over_to_the_quadruped_before_its_edge(towards_a_step):
    decisions = towards_a_step.decisions
    switches = decisions[decisions["next_gait"] == "quadruped"]
    assert len(switches) == 1, decisions[["time_s", "cog_x_m", "next_gait"]]
    switch = switches.iloc[0]
    assert 0.6 < switch["cog_x_m"] < STEP_X_M  # decided before the edge, once it was near
    before = decisions.iloc[0]
    assert switch["reward_biped"] < switch["reward_quadruped"] < before["reward_biped"]
    assert towards_a_step.log["mode"].iloc[-1] in ("stopping", "transition")
    assert not towards_a_step.log["fall"].any()


def test_on_flat_ground_the_same_walk_stays_biped_and_speeds_up():
    flat = walk(Course("flat", (Flat(3.0),), goal_m=3.0))
    assert (flat.decisions["next_gait"] == "biped").all()
    assert flat.decisions["speed_cmd_mps"].iloc[-1] > flat.decisions["speed_cmd_mps"].iloc[0]


def test_fig10_is_written(towards_a_step, tmp_path):
    plot_fig10(towards_a_step, paper_model(), tmp_path / "fig10.png")
    assert (tmp_path / "fig10.png").read_bytes()[:4] == b"\x89PNG"


def test_the_shipped_model_reads_the_commanded_speed_and_its_fig10_is_written(tmp_path):
    model = load_model(DEFAULT_MODEL)
    assert model.limits.columns[-1] == "x7"
    episode = run_episode(EpisodeConfig(course=Course("flat", (Flat(2.0),), goal_m=2.0), duration_s=4.0),
                          locomotion_policy(model))
    x7 = episode.decisions["decision_x7"]
    assert len(x7) >= 2 and x7.between(0.0, 0.08).all()  # above the slowest biped speed, within its range
    plot_fig10(episode, model, tmp_path / "fig10.png")
    assert (tmp_path / "fig10.png").read_bytes()[:4] == b"\x89PNG"
    plot_risk_band(episode, model, tmp_path / "band.png")  # it has CPT counts: S with its credible band
    assert (tmp_path / "band.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(InvalidModelError, match="no cpt_counts"):
        plot_risk_band(episode, paper_model(), tmp_path / "none.png")


def test_an_unknown_strategy_is_named():
    with pytest.raises(SystemExit):
        main(["course", "--strategy", "random"])


def test_a_parameter_file_sets_the_locomotion_parameters(tmp_path):
    (tmp_path / "slow.toml").write_text("initial_speed_mps = { biped = 0.06, quadruped = 0.02 }\n")
    main(["course", "--course", "flat", "--duration", "0.5", "--params", str(tmp_path / "slow.toml"),
          "--out", str(tmp_path / "run")])
    first = pd.read_parquet(tmp_path / "run" / "decisions.parquet")["speed_cmd_mps"].iloc[0]
    assert abs(first - 0.06) <= 0.06 / 16 + 1e-12  # one speed step (Table I's default would start at 0.08)
