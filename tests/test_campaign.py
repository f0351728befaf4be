"""Campaigns: seeded conditions, parallel runs (local and Dask), parquet batches that resume."""

import functools
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import Executor, Future
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from falling_risk.bundled import bundled_path
from learning.campaign.conditions import (
    START_CLEARANCE_M,
    CampaignConfig,
    InvalidCampaignError,
    episode_conditions,
    load_campaign_config,
)
from learning.campaign.runner import (
    MANIFEST,
    CampaignMismatchError,
    batch_path,
    load_logs,
    load_manifest,
    run_campaign,
    run_conditions,
)
from robot.episode.runner import start_front_m

ROOT = Path(__file__).resolve().parents[1]
#: Six 1 s episodes, two to a batch: three batch files.
SHORT = load_campaign_config("tiny").updated({"duration_s": 1.0})


def _same_logs(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True))


def _each_episode_once(out, config) -> pd.DataFrame:
    """The campaign in ``out`` is whole: every episode in the manifest and the logs, none twice."""
    manifest = load_manifest(out)
    assert manifest.index.tolist() == list(range(config.episodes))
    logs = load_logs(out, include_diverged=True)
    assert sorted(logs["episode"].unique()) == list(range(config.episodes))
    assert not logs.duplicated(["episode", "time_s"]).any()
    return logs


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return out, run_campaign(SHORT, out, workers=2)


def test_conditions_are_a_pure_function_of_config_and_index():
    after_others = [episode_conditions(SHORT, i) for i in (5, 4, 3)][-1]
    assert episode_conditions(SHORT, 3) == after_others  # drawn alone or after others: the same
    assert episode_conditions(SHORT, 3) != episode_conditions(SHORT, 4)
    harder = SHORT.updated({"pushes.force_n": [200.0, 300.0], "pushes.count": 2})
    a, b = episode_conditions(SHORT, 2), episode_conditions(harder, 2)
    assert (a.course, a.gait, a.speed, a.noise) == (b.course, b.gait, b.speed, b.noise)  # other parts keep their draws
    assert len(b.pushes) == 2 and all(200 <= (p.force_n[0] ** 2 + p.force_n[1] ** 2) ** 0.5 <= 300 for p in b.pushes)


def test_rough_ground_is_foam_by_its_probability_and_other_draws_stay():
    config = load_campaign_config("default")
    rough = [i for i in range(60) if episode_conditions(config, i).record()["terrain"] == "rough"]
    foam = {p: config.updated({"course.rough.soft_probability": p}) for p in (0.0, 0.5, 1.0)}
    soft = {p: [episode_conditions(c, i).course.segments[1].soft for i in rough] for p, c in foam.items()}
    assert not any(soft[0.0]) and all(soft[1.0]) and 0 < sum(soft[0.5]) < len(rough)
    assert [episode_conditions(foam[0.0], i) for i in range(60)] == [episode_conditions(config, i) for i in range(60)]
    boxes = [episode_conditions(foam[p], rough[0]).course.segments[1] for p in (0.0, 1.0)]
    assert boxes[0].boxes_m().tolist() == boxes[1].boxes_m().tolist()  # the same boxes, of foam


def test_with_same_distance_a_slower_gait_walks_longer_and_other_draws_stay():
    config = load_campaign_config("default")
    same = config.updated({"same_distance": True})
    ratio = sum(config.values["speed.biped_mps"]) / sum(config.values["speed.quadruped_mps"])  # mean speeds
    for i in range(40):
        before, after = episode_conditions(config, i), episode_conditions(same, i)
        assert before.duration_s == config.values["duration_s"]
        assert after.duration_s == pytest.approx(before.duration_s * (ratio if after.gait == "quadruped" else 1.0),
                                                 abs=1e-3)
        assert (after.course, after.gait, after.speed, after.pushes) == (before.course, before.gait, before.speed,
                                                                        before.pushes)
    crawl_only = config.updated({"same_distance": True, "gait": {"quadruped": 1.0}})
    assert episode_conditions(crawl_only, 0).duration_s == config.values["duration_s"]  # the fastest gait drawn
    stored = dict(same.values)
    del stored["same_distance"]  # a campaign made before the key: every episode lasted duration_s
    assert CampaignConfig.from_stored(stored).values["same_distance"] is False


@pytest.mark.slow
def test_the_tiny_campaign_draws_every_terrain_both_gaits_speed_changes_and_pushes():
    drawn = [episode_conditions(SHORT, i) for i in range(SHORT.episodes)]
    many = [episode_conditions(SHORT.updated({"episodes": 60}), i) for i in range(60)]
    assert {c.record()["terrain"] for c in many} == {"flat", "rough", "bumps", "steps", "slope"}
    assert {c.gait for c in drawn} == {"biped", "quadruped"}
    assert any(c.speed.at_s is not None for c in drawn) and any(c.pushes for c in drawn)
    for c in many:
        low, high = SHORT.values[f"speed.{c.gait}_mps"]
        assert low <= c.speed(0.0) <= high and low <= c.speed(10.0) <= high
        assert 0.5 <= c.course.segments[0].friction <= 1.0
        assert c.course.segments[0].length_m >= start_front_m(c.gait) + START_CLEARANCE_M  # the start is on the lead


@pytest.mark.parametrize("change, message", [
    ({"pushes.magnitude_n": 3}, "unknown keys ['pushes.magnitude_n']"),
    ({"course.friction": [1.0, 0.5]}, "course.friction: expected a number >= 0 or [low, high]"),
    ({"gait": {"hopping": 1}}, "gait: unknown choices ['hopping']"),
    ({"speed.quadruped_mps": [0.02, 0.3]}, "speed.quadruped_mps: the quadruped walker takes at most 0.05 m/s"),
    ({"pushes.body": "tail"}, "pushes.body: no body 'tail' on the robot"),
    ({"course.rough.soft_probability": 1.5}, "course.rough.soft_probability"),
    ({"same_distance": "yes"}, "same_distance: expected true or false, got 'yes'"),
])
def test_a_bad_config_is_refused_naming_the_key(change, message):
    with pytest.raises(InvalidCampaignError) as error:
        SHORT.updated(change)
    assert message in str(error.value)


def test_a_campaign_file_error_names_the_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('name = "c"\nseed = 0\n')
    with pytest.raises(InvalidCampaignError, match=r"c.toml: episodes: missing"):
        CampaignConfig.from_toml(path)


@pytest.mark.slow
def test_a_campaign_writes_one_parquet_file_per_batch_and_a_manifest(local_run):
    out, manifest = local_run
    assert sorted(p.name for p in out.glob("batch-*.parquet")) == [f"batch-0000{b}.parquet" for b in range(3)]
    logs = _each_episode_once(out, SHORT)
    assert set(manifest["outcome"]) <= {"goal", "fall", "diverged", "timeout"}
    assert manifest["batch"].tolist() == [0, 0, 1, 1, 2, 2]
    assert json.loads((out / MANIFEST).read_text())["config"] == SHORT.values
    three = episode_conditions(SHORT, 3)
    assert manifest.loc[3, "conditions"]["gait"] == three.gait == manifest.loc[3, "gait"]
    log, summary = run_conditions(three)  # the same episode again, in this process: the same rows
    _same_logs(logs[logs["episode"] == 3].drop(columns=["episode", "outcome", "diverged"]), log)
    assert summary["outcome"] == manifest.loc[3, "outcome"]


@pytest.mark.slow
def test_a_dask_cluster_runs_the_same_campaign(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    config = SHORT.updated({"episodes": 4})
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        run_campaign(config, tmp_path, scheduler=cluster.scheduler_address)
    logs = _each_episode_once(tmp_path, config)
    local = load_logs(local_run[0], include_diverged=True)
    _same_logs(logs, local[local["episode"] < 4])


@pytest.mark.slow
def test_another_config_in_the_same_directory_is_refused_naming_what_differs(local_run):
    out, _ = local_run
    with pytest.raises(CampaignMismatchError, match=r"2 key\(s\) differ.*duration_s: 1.0 != 2.0; seed: 0 != 7"):
        run_campaign(SHORT.updated({"duration_s": 2.0, "seed": 7}), out)


@pytest.mark.slow
def test_a_finished_campaign_runs_nothing_again(local_run):
    out, manifest = local_run
    before = {p: p.stat().st_mtime_ns for p in out.glob("batch-*.parquet")}
    again = run_campaign(SHORT, out, run=_must_not_run)
    assert again.index.tolist() == manifest.index.tolist()
    assert {p: p.stat().st_mtime_ns for p in out.glob("batch-*.parquet")} == before


@pytest.mark.slow
def test_a_campaign_made_before_a_key_existed_resumes_as_the_same_campaign(local_run, tmp_path):
    out, manifest = local_run
    older = tmp_path / "older"
    older.mkdir()
    for path in out.glob("batch-*.parquet"):
        (older / path.name).write_bytes(path.read_bytes())
    stored = json.loads((out / MANIFEST).read_text())
    del stored["config"]["course.rough.soft_probability"]  # a key added later, at its default
    (older / MANIFEST).write_text(json.dumps(stored))
    assert run_campaign(SHORT, older, run=_must_not_run).index.tolist() == manifest.index.tolist()
    with pytest.raises(CampaignMismatchError, match="course.rough.soft_probability: 0.0 != 0.5"):
        run_campaign(SHORT.updated({"course.rough.soft_probability": 0.5}), older)


def _must_not_run(conditions):
    raise AssertionError(f"episode {conditions.episode} ran again")


def _start_campaign(tmp_path, workers: int) -> tuple[subprocess.Popen, Path, Path]:
    """``falling-risk campaign`` on the tiny campaign cut to 1 s episodes; return once batch 0 is written."""
    config = tmp_path / "short.toml"
    config.write_text(bundled_path("campaigns", "tiny.toml").read_text().replace("duration_s = 2.0",
                                                                                     "duration_s = 1.0"))
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "falling_risk", "campaign", str(config), "--out", str(out),
                                "--workers", str(workers)], cwd=ROOT, start_new_session=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not batch_path(out, 0).exists():
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "no batch file within 60 s"
        time.sleep(0.05)
    return process, config, out


@pytest.mark.slow
def test_a_killed_campaign_resumes_without_losing_or_duplicating_an_episode(tmp_path):
    process, config, out = _start_campaign(tmp_path, workers=1)
    os.killpg(process.pid, signal.SIGKILL)  # the campaign and its worker, mid-way
    process.wait()
    assert not batch_path(out, 2).exists()
    first = batch_path(out, 0).read_bytes()
    run_campaign(config, out, workers=2)
    _each_episode_once(out, SHORT)
    assert batch_path(out, 0).read_bytes() == first  # kept, not run again


@pytest.mark.slow
def test_a_terminated_campaign_leaves_no_worker_behind(tmp_path):
    psutil = pytest.importorskip("psutil")
    process, _, _ = _start_campaign(tmp_path, workers=2)
    workers = psutil.Process(process.pid).children()
    process.terminate()
    assert process.wait(timeout=30) == 128 + signal.SIGTERM
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert workers and not alive


def _dies_once(marker: Path, conditions):
    """Kill this worker process the first time episode 3 comes to it; run every other episode."""
    if conditions.episode == 3:
        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            pass
        else:
            os._exit(1)
    return run_conditions(conditions)


@pytest.mark.slow
def test_a_worker_dying_is_replaced_and_its_episodes_run_again(tmp_path):
    marker = tmp_path / "died"
    run_campaign(SHORT, tmp_path / "out", workers=2, run=functools.partial(_dies_once, marker))
    assert marker.exists()
    _each_episode_once(tmp_path / "out", SHORT)


def _diverges_at_1(conditions):
    """A stand-in for the simulator: two rows an episode, and episode 1 diverged."""
    outcome = "diverged" if conditions.episode == 1 else "timeout"
    log = pd.DataFrame({"time_s": [0.0, 0.02], "x1": [0.01, float("nan")], "gait": conditions.gait})
    return log, {"outcome": outcome, "time_s": 0.02}


def test_diverged_episodes_are_recorded_and_left_out_of_training_logs(tmp_path):
    manifest = run_campaign(SHORT, tmp_path, executor=_InProcess(), run=_diverges_at_1)
    assert manifest["diverged"].tolist() == [False, True, False, False, False, False]
    assert manifest.loc[1, "outcome"] == "diverged"
    assert 1 not in set(load_logs(tmp_path)["episode"])
    assert set(load_logs(tmp_path, include_diverged=True)["episode"]) == set(range(6))


def test_a_batch_file_half_written_when_the_campaign_died_is_run_again(tmp_path):
    config = SHORT.updated({"episodes": 4})
    run_campaign(config, tmp_path, executor=_InProcess(), run=_diverges_at_1)
    # As if killed while writing batch 1: a half-written temporary file instead of the batch file, and a
    # manifest that even lists batch 1's episodes. The batch files are what counts.
    batch_path(tmp_path, 1).unlink()
    half = tmp_path / ".batch-00001.parquet.4242.tmp"
    half.write_bytes(b"PAR1 and then nothing")
    run_campaign(config, tmp_path, executor=_InProcess(), run=_diverges_at_1)
    assert not half.exists()
    _each_episode_once(tmp_path, config)


class _InProcess(Executor):
    """An executor that runs each call at once, in this process."""

    def submit(self, function, *args):
        future = Future()
        future.set_result(function(*args))
        return future


def test_model_errors_are_drawn_into_the_simulated_body_only():
    from robot.sim.body import BodyErrors, apply_body_errors, build_robot
    config = load_campaign_config("default")
    errors = [episode_conditions(config, i).body_errors for i in range(20)]
    assert all(0.9 <= e.mass_scale <= 1.1 and 0.7 <= e.servo_gain_scale <= 1.3 for e in errors)
    assert len({e.mass_scale for e in errors}) == 20  # drawn, and per episode
    assert episode_conditions(config, 3).body_errors == episode_conditions(config, 3).body_errors
    assert episode_conditions(load_campaign_config("tiny"), 0).body_errors == BodyErrors()  # no [model]: none
    robot = build_robot()
    nominal_mass, nominal_com = robot.skeleton.getMass(), robot.torso.getLocalCOM().copy()
    apply_body_errors(robot, BodyErrors(mass_scale=1.1, torso_com_offset_m=(0.02, 0.0, 0.0)))
    assert robot.skeleton.getMass() == pytest.approx(1.1 * nominal_mass)
    assert np.allclose(robot.torso.getLocalCOM(), nominal_com + [0.02, 0.0, 0.0])
    with pytest.raises(ValueError, match="mass_scale"):
        BodyErrors(mass_scale=0.0)
    with pytest.raises(ValueError, match="torso_com_offset_m"):
        BodyErrors(torso_com_offset_m=(0.5, 0.0, 0.0))


def test_the_harder_campaign_draws_every_sensed_condition_past_the_default_range_and_no_push():
    default, harder = load_campaign_config("default").values, load_campaign_config("harder").values
    past = {"course.rough.height_m": "above", "course.bumps.height_m": "above", "course.steps.rise_m": "above",
            "course.slope.angle_rad": "above", "model.mass_scale": "above", "model.torso_com_x_m": "above",
            "model.servo_gain_scale": "below"}
    for key, side in past.items():
        low, high = harder[key]
        assert (low >= default[key][1]) if side == "above" else (high <= default[key][0]), key
    assert list(harder["pushes.count"]) == [0, 0]
    same = set(default) - set(past) - {"name", "description", "episodes", "pushes.count"}
    assert {key: harder[key] for key in same} == {key: default[key] for key in same}
