"""Watching a run: poses kept with the episode (and nothing else changed), the GIF, the stills and the HTML page."""

import base64
import dataclasses
import json
import re
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from falling_risk.cli import main
from robot.episode import EpisodeConfig, run_episode
from robot.episode.render import Camera, ffmpeg_found, load_poses, load_run, save_poses
from robot.episode.render.scene import body_colours, box_faces, draw_list, terrain_faces
from robot.sim import body_spec
from robot.sim.terrain import Bumps, Flat, RoughGround, Slope, Steps, Terrain

ONE_SECOND = EpisodeConfig(course="paper_experiment", duration_s=1.0, seed=2)
NODE = shutil.which("node")


@pytest.fixture(scope="module")
def episode():
    return run_episode(dataclasses.replace(ONE_SECOND, record_poses=True))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A folder as ``falling-risk episode`` writes it: 1 s on the paper's course (the cushions in view)."""
    folder = tmp_path_factory.mktemp("run")
    assert main(["-q", "episode", "--course", "paper_experiment", "--duration", "1.0", "--out", str(folder)]) == 0
    return folder


@pytest.fixture(scope="module")
def rendered(run_dir):
    assert main(["-q", "render", str(run_dir), "--fps", "10", "--size", "320x200"]) == 0
    return run_dir


def _error_line(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith("falling-risk render: error: ")
    return errors[0]


def test_poses_change_nothing_in_the_episode(episode):
    without = run_episode(ONE_SECOND)
    assert without.poses is None  # off by default: campaign episodes keep their logs only
    pd.testing.assert_frame_equal(episode.log, without.log, check_exact=True)


def test_every_body_has_a_pose_at_every_log_row_and_its_box(episode):
    poses = episode.poses
    bodies = 30 + 16  # the links, and four rubber pads under each sole and each hand (robot.sim.body)
    assert len(poses.bodies) == bodies and poses.position_m.shape == (len(episode.log), bodies, 3)
    np.testing.assert_array_equal(poses.time_s, episode.log["time_s"])
    np.testing.assert_allclose(np.linalg.norm(poses.quaternion_xyzw, axis=-1), 1.0, atol=1e-6)
    np.testing.assert_allclose(poses.box_size_m[poses.bodies.index("torso")], body_spec.TORSO.size_m)
    corners = poses.box_corners_m(0)
    pads = [i for i, name in enumerate(poses.bodies) if "_sole_pad_" in name]
    assert len(pads) == 8
    assert np.abs(corners[pads, :, 2].min(axis=1) - 0.001).max() < 2e-3  # soles flat on the ground at the start
    pelvis = corners[poses.bodies.index("pelvis")].mean(axis=0)
    assert 0.4 < pelvis[2] < 0.6


def test_poses_round_trip_through_the_file(episode, tmp_path):
    save_poses(episode.poses, tmp_path / "poses.npz")
    again = load_poses(tmp_path / "poses.npz")
    assert again.bodies == episode.poses.bodies
    for field in dataclasses.fields(again):
        np.testing.assert_array_equal(getattr(again, field.name), getattr(episode.poses, field.name))


def test_the_episode_command_writes_poses_beside_the_log(run_dir):
    log = pd.read_parquet(run_dir / "episode.parquet")
    poses = load_poses(run_dir / "poses.npz")
    np.testing.assert_array_equal(poses.time_s, log["time_s"])
    assert json.loads((run_dir / "summary.json").read_text())["course"] == "paper_experiment"


def test_the_terrain_is_drawn_where_the_ground_truth_has_it():
    terrain = Terrain.from_segments([Flat(0.5), Steps((0.05, -0.05), (0.3, 0.3)), Slope(0.1, 1.0, 0.5, descend=True),
                                     Flat(0.5), RoughGround(0.6, seed=1), Bumps(1.0, (0.5,))])
    ground, on_top = terrain_faces(terrain.blocks, terrain.cylinders, terrain.ramps, (-1.0, terrain.end_x_m + 1.0))
    for faces in (ground, on_top):
        np.testing.assert_allclose(np.linalg.norm(faces.normals, axis=1), 1.0)
    tops = ground.centroids[ground.normals[:, 2] > 0.99]  # the checker's squares, level or inclined
    cushions = terrain.blocks[terrain.blocks[:, 3] - terrain.blocks[:, 2] < 1.0]
    truth = terrain.height_at(tops[:, 0], tops[:, 1])
    bare = (tops[:, 0] < 4.1) | (tops[:, 0] > 5.7)  # off the cushions (4.1 to 4.7 m) and the bump (to 5.7 m)
    np.testing.assert_allclose(tops[bare, 2], truth[bare], atol=1e-9)
    assert (tops[:, 2] <= truth + 1e-9).all()  # elsewhere under what lies on the ground
    assert (np.abs(ground.normals[:, 0]) == 1).sum() == 2  # the two risers of the steps; slopes have none
    assert len(on_top.colours) == 5 * len(cushions) + 17  # a cushion's top and four sides; the bump's top and 16
    np.testing.assert_allclose(on_top.vertices[:, 2].max(), max(cushions[:, 5].max(), terrain.cylinders[0, 4]))


def test_the_gif_has_one_frame_per_tenth_of_a_second_and_moves(rendered):
    frames = load_run(rendered).frames(10)
    assert len(frames) == 10  # 50 poses in 1 s, every 5th
    with Image.open(rendered / "render.gif") as gif:
        assert gif.n_frames == len(frames) and gif.size == (320, 200)
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any(axis=-1).mean() > 0.005  # the robot walks, the ground moves past, the clock runs


def _page(folder) -> str:
    return (folder / "render.html").read_text(encoding="utf-8")


def _page_data(page: str) -> dict:
    return json.loads(re.search(r'<script type="application/json" id="run-data">(.*?)</script>', page, re.DOTALL)
                      .group(1).replace("<\\/", "</"))


def _page_script(page: str) -> str:
    return re.findall(r"<script>(.*?)</script>", page, re.DOTALL)[-1]


def test_the_page_is_self_contained_and_holds_every_pose(rendered):
    page = _page(rendered)
    assert not re.search(r"https?://", page) and not re.search(r"<(script|link|img)[^>]+(src|href)=", page)
    data = _page_data(page)
    poses = load_poses(rendered / "poses.npz")
    assert len(data["time"]) == len(poses.time_s) == len(data["captions"])
    position = np.frombuffer(base64.b64decode(data["position"]), dtype="<f4").reshape(poses.position_m.shape)
    np.testing.assert_array_equal(position, poses.position_m)
    assert re.fullmatch(r"t = 0\.00 s   biped \(walking\)   0\.\d{3} m/s", data["captions"][0][0])
    assert data["bodies"] == list(poses.bodies)


@pytest.mark.skipif(NODE is None, reason="node is not on PATH")
def test_the_page_script_is_valid_javascript(rendered, tmp_path):
    (tmp_path / "viewer.js").write_text(_page_script(_page(rendered)))
    subprocess.run([NODE, "--check", str(tmp_path / "viewer.js")], check=True, capture_output=True)


#: Runs the page's script in node against stubs of the page's elements and a canvas that records its polygons.
_STUB_PAGE = r"""
const fs = require("fs"), vm = require("vm");
const [script, json, width, height] = [fs.readFileSync(process.argv[2], "utf8"), fs.readFileSync(process.argv[3], "utf8"),
                                       Number(process.argv[4]), Number(process.argv[5])];
let path = [], polygons = [], texts = [];
const ctx = {beginPath() { path = []; }, moveTo(x, y) { path.push([x, y]); }, lineTo(x, y) { path.push([x, y]); },
             closePath() {}, fill() { polygons.push(path); }, stroke() {}, fillRect() {}, fillText(t) { texts.push(t); }};
const element = () => ({addEventListener() {}, value: "0", max: "0", textContent: ""});
const elements = {"run-data": {textContent: json}, time: element(), play: element(),
                  view: Object.assign(element(), {width, height, getContext: () => ctx})};
let nextTick = null;
const sandbox = {document: {getElementById: (id) => elements[id]}, window: {addEventListener() {}},
                 requestAnimationFrame(callback) { nextTick = callback; }, atob};
vm.createContext(sandbox);
vm.runInContext(script, sandbox);
const viewer = sandbox.window.viewer, out = [];
for (const frame of [0, viewer.frameCount - 1]) {
  polygons = []; texts = [];
  const painted = viewer.draw(frame);
  out.push({frame, painted, polygons, texts, slider: elements.time.value});
}
polygons = [];
viewer.draw(0);
nextTick(1000);
nextTick(1500);  // half a second later, playing
console.log(JSON.stringify({frames: out, played: Number(elements.time.value)}));
"""


@pytest.mark.skipif(NODE is None, reason="node is not on PATH")
def test_the_page_script_draws_the_scene_the_animation_draws(rendered, tmp_path):
    page = _page(rendered)
    data = _page_data(page)
    (tmp_path / "viewer.js").write_text(_page_script(page))
    (tmp_path / "data.json").write_text(json.dumps(data))
    (tmp_path / "stub.js").write_text(_STUB_PAGE)
    result = subprocess.run([NODE, str(tmp_path / "stub.js"), str(tmp_path / "viewer.js"), str(tmp_path / "data.json"),
                             str(data["width"]), str(data["height"])], capture_output=True, text=True, check=True)
    drawn = json.loads(result.stdout)
    assert data["time"][drawn["played"]] == pytest.approx(data["time"][0] + 0.5, abs=0.021)
    run, camera = load_run(rendered), Camera(width_px=data["width"], height_px=data["height"])
    terrain = terrain_faces(run.poses.blocks, run.poses.cylinders, run.poses.ramps, run.terrain_range_m)
    for frame in drawn["frames"]:
        robot = box_faces(run.poses.box_corners_m(frame["frame"]), body_colours(run.poses.bodies))
        polygons, _ = draw_list([*terrain, robot], camera, run.targets_m[frame["frame"]])
        assert frame["painted"] == len(polygons) == len(frame["polygons"]) > 100
        python = [np.column_stack([p[:, 0], data["height"] - p[:, 1]]) for p in polygons]  # the canvas's y is down
        for i, js in enumerate(np.array(p) for p in frame["polygons"]):
            # the same faces in the same place and order, but for faces about as deep (float32 against float64)
            assert any(p.shape == js.shape and np.abs(p - js).max() < 0.05 for p in python[max(0, i - 3):i + 4]), i
        assert data["captions"][frame["frame"]][0] in frame["texts"] and frame["slider"] == str(frame["frame"])


def test_stills_at_the_times_asked(run_dir, tmp_path):
    assert main(["-q", "render", str(run_dir), "--frames", "0.2,0.9", "--out", str(tmp_path), "--name", "still"]) == 0
    for name in ("still_000.20s.png", "still_000.90s.png"):  # the poses at 0.201 and 0.901 s
        with Image.open(tmp_path / name) as image:
            assert image.size == (640, 400)


def test_a_folder_without_poses_is_named_in_one_line(tmp_path, capsys):
    pd.DataFrame({"time_s": [0.0]}).to_parquet(tmp_path / "episode.parquet")
    assert f"{tmp_path}: no poses.npz" in _error_line(["render", str(tmp_path)], capsys)


def test_a_broken_poses_file_is_named_in_one_line(tmp_path, capsys):
    (tmp_path / "poses.npz").write_bytes(b"not a zip")
    (tmp_path / "episode.parquet").write_bytes(b"")
    assert f"{tmp_path / 'poses.npz'}: not a poses file" in _error_line(["render", str(tmp_path)], capsys)


@pytest.mark.parametrize("options, message", [
    (["--fps", "60"], "fps: expected a frame rate in (0, 50]"),
    (["--start", "0.8", "--end", "0.5"], "start 0.8 s, end 0.5 s: no pose in that window"),
    (["--frames", "3.0"], "frame at 3 s: outside the run (0.001 to 0.981 s)"),
    (["--formats", "gif,avi"], "argument --formats: expected some of gif, mp4, html"),
    (["--size", "20x20"], "argument --size: expected WIDTHxHEIGHT in pixels, each 64 to 4096"),
], ids=["fps", "window", "still", "format", "size"])
def test_bad_options_are_named_in_one_line(run_dir, options, message, capsys, tmp_path):
    assert message in _error_line(["render", str(run_dir), "--out", str(tmp_path), *options], capsys)


@pytest.mark.skipif(ffmpeg_found(), reason="ffmpeg is on PATH: MP4 can be written")
def test_mp4_without_ffmpeg_is_named_in_one_line(run_dir, capsys, tmp_path):
    assert "--formats mp4: ffmpeg is not on PATH" in _error_line(
        ["render", str(run_dir), "--formats", "mp4", "--out", str(tmp_path)], capsys)
