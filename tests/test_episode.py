"""The episode runner: a log per control period, a summary, and the same episode for the same seed."""

import numpy as np
import pytest

from falling_risk.cli import main
from robot.episode.measurements import MEASUREMENTS
from robot.episode.observe import mean_errors
from robot.episode.runner import EpisodeConfig, InvalidEpisodeError, run_episode, start_front_m
from robot.gait.switcher import GaitSwitcher
from robot.sim.body import build_robot
from robot.sim.course import Course
from robot.sim.terrain import Flat, Steps
from robot.sim.world import Push

SHORT = EpisodeConfig(course="flat", speed_mps=0.08, seed=3, duration_s=4.0)


@pytest.fixture(scope="module")
def episode():
    return run_episode(SHORT)


@pytest.mark.slow
def test_a_short_flat_episode_runs_out_its_time_upright(episode):
    assert episode.summary["outcome"] == "timeout"
    assert len(episode.log) == pytest.approx(4.0 / SHORT.control_period_s, abs=2)
    assert not episode.log["fall"].any()
    assert episode.summary["distance_m"] > 0.1


@pytest.mark.slow
def test_x1_to_x6_are_finite_and_in_their_units(episode):
    x = episode.log.loc[episode.log["time_s"] > 0.5, list(MEASUREMENTS)].to_numpy()
    assert np.isfinite(x).all()
    assert (x[:, [0, 1, 2, 3, 5]] >= 0).all()  # norms and heights; the slope x5 is signed
    assert x[:, 0].max() < 0.2 and x[:, 1].max() < 0.05  # ZMP, COG errors [m]
    assert x[:, 2].max() < 0.1 and x[:, 3].max() < 1.0  # tilt [rad], rate [rad/s]
    assert np.abs(x[:, 4]).max() < 0.05 and x[:, 5].max() < 0.02  # flat ahead: slope [rad], step [m]


@pytest.mark.slow
def test_the_log_carries_gait_speed_phase_and_ground_truth(episode):
    for column in ("gait", "speed_cmd_mps", "phase", "double_support", "cog_x_m", "support_margin_m",
                   "terrain_left_m", "step_height_ahead_true_m", "fall"):
        assert column in episode.log
    assert episode.log["double_support"].any() and (~episode.log["double_support"]).any()
    assert (episode.log["support_margin_m"].dropna() > -0.05).all()


@pytest.mark.slow
def test_the_same_seed_gives_the_same_episode_and_another_seed_another(episode):
    again = run_episode(SHORT)
    np.testing.assert_array_equal(again.log[list(MEASUREMENTS[:4])], episode.log[list(MEASUREMENTS[:4])])
    other = run_episode(EpisodeConfig(course="flat", speed_mps=0.08, seed=4, duration_s=1.0))
    assert not np.array_equal(other.log["x1"].to_numpy(), episode.log["x1"].to_numpy()[: len(other.log)])


@pytest.mark.slow
def test_a_strong_push_ends_the_episode_with_a_fall_in_the_log():
    pushed = run_episode(EpisodeConfig(course="flat", duration_s=6.0,
                                       pushes=(Push("torso", (0.0, 80.0, 0.0), start_s=2.0, duration_s=0.3),)))
    assert pushed.summary["outcome"] == "fall"
    assert pushed.log["fall"].iloc[-1] and not pushed.log["fall"].iloc[:-1].any()
    assert 2.0 < pushed.summary["time_s"] < 6.0


@pytest.mark.slow
def test_the_command_line_writes_a_parquet_log_and_a_plot(tmp_path):
    import pandas as pd

    assert main(["episode", "--course", "flat", "--duration", "1.0", "--out", str(tmp_path)]) == 0
    log = pd.read_parquet(tmp_path / "episode.parquet")
    assert list(MEASUREMENTS) == [c for c in log.columns if c in MEASUREMENTS]
    assert (tmp_path / "episode.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("changes, message", [
    ({"duration_s": 0.0}, "duration_s: must be a positive"),
    ({"control_period_s": 0.0155}, "control_period_s: 0.0155 s is not a whole number"),
    ({"speed_mps": -0.1}, "speed_mps: expected a speed in \\[0, 0.2\\] m/s"),
    ({"speed_mps": 0.3}, "speed_mps: expected a speed in \\[0, 0.2\\] m/s \\(the biped walker's range\\)"),
    ({"laser_noise_m": -1.0}, "laser_noise_m"),
    ({"transition_s": float("nan")}, "transition_s: must be a positive"),
])
def test_a_bad_episode_config_names_the_key(changes, message):
    with pytest.raises(ValueError, match=message):
        EpisodeConfig(**changes)


def test_an_unknown_course_or_gait_is_named():
    with pytest.raises(ValueError, match="nowhere"):
        run_episode(EpisodeConfig(course="nowhere", duration_s=0.1))
    with pytest.raises(ValueError, match="gait: expected one of \\['biped', 'quadruped'\\], got 'brachiation'"):
        EpisodeConfig(gait="brachiation", duration_s=0.1)


def test_an_unknown_gait_reads_the_same_in_the_config_and_the_switcher():
    message = "gait: expected one of \\['biped', 'quadruped'\\], got 'brachiation'"
    with pytest.raises(InvalidEpisodeError, match=message):
        EpisodeConfig(gait="brachiation")
    switcher = GaitSwitcher(build_robot(), "biped")
    for ask in (lambda: GaitSwitcher(build_robot(), "brachiation"), lambda: switcher.command("brachiation", 0.08)):
        with pytest.raises(ValueError, match=message):
            ask()


def test_a_decision_averages_each_error_over_the_samples_that_have_it():
    samples = [np.array([0.1, 0.2, np.nan, 0.4]), np.array([0.3, 0.2, np.nan, np.nan])]
    np.testing.assert_array_equal(mean_errors(samples), [0.2, 0.2, np.nan, 0.4])
    assert np.isnan(mean_errors([])).all()


@pytest.mark.slow
def test_the_same_seed_gives_the_same_crawl_whatever_the_hash_seed():
    # Sets of limbs must not set the order of a sum: a crawl once differed between processes.
    import os
    import subprocess
    import sys

    code = ("from robot.episode import EpisodeConfig, run_episode; "
            "log = run_episode(EpisodeConfig(gait='quadruped', speed_mps=0.025, seed=1, duration_s=8.0)).log; "
            "print(repr(log['cog_x_m'].iloc[-1]), repr(log['x1'].sum()))")
    outputs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                              env={**os.environ, "PYTHONHASHSEED": seed}).stdout for seed in ("1", "2", "3")}
    assert len(outputs) == 1, outputs


def test_an_episode_that_would_start_with_a_limb_inside_the_terrain_is_refused():
    """On all fours the hands reach start_front_m ahead: a 30 mm step 0.3 m ahead is under them."""
    course = Course("a step under the hands", (Flat(0.3), Steps((0.03,), (0.5,))), goal_m=0.8)
    assert 0.3 < start_front_m("quadruped") and start_front_m("biped") < 0.3
    with pytest.raises(InvalidEpisodeError, match="quadruped's start pose puts .*left_hand.* inside the terrain"):
        run_episode(EpisodeConfig(course=course, gait="quadruped", speed_mps=0.025, duration_s=0.1))
    assert run_episode(EpisodeConfig(course=course, gait="biped", speed_mps=0.04, duration_s=0.1)).summary["time_s"] > 0
