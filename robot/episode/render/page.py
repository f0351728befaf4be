"""A run as one self-contained HTML page: the frames' data and the viewer's script inline, no network.

The page holds, for every frame, each body's position and quaternion
(float32, base64), the caption, and once the boxes, their colours and the
terrain's faces (:mod:`~robot.episode.render.scene`); the script
(:mod:`~robot.episode.render.viewer`) draws it on a canvas. A browser opens
it from the disk: about 1.2 kB per frame, 60 kB per simulated second at
every pose (5.7 MB for the 93 s paper course).
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from robot.episode.render.run import Run
from robot.episode.render.scene import (
    BOX_FACES,
    LIGHT,
    SKY,
    TARGET_HEIGHT_M,
    VIEW_HALF_LENGTH_M,
    Camera,
    body_colours,
    terrain_faces,
)
from robot.episode.render.viewer import VIEWER_JS

_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 1em; font: 14px sans-serif; background: #f4f4f4; }}
canvas {{ display: block; border: 1px solid #bbb; cursor: grab; max-width: 100%; }}
#controls {{ display: flex; gap: 0.8em; align-items: center; margin-top: 0.5em; width: {width}px; max-width: 100%; }}
#time {{ flex: 1; }}
</style>
</head>
<body>
<canvas id="view" width="{width}" height="{height}"></canvas>
<div id="controls"><button id="play">pause</button><input id="time" type="range" min="0" max="0" step="1" value="0">
<span>drag: orbit, wheel: zoom, space: play/pause</span></div>
<script type="application/json" id="run-data">{data}</script>
<script>{script}</script>
</body>
</html>
"""


def _base64_floats(values: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode("ascii")


def _rounded(values: np.ndarray, digits: int = 4) -> list:
    return np.round(np.asarray(values, dtype=float), digits).tolist()


def _page_data(run: Run, frames, camera: Camera) -> dict:
    """What the page's script reads: the frames' poses and captions, the boxes, the terrain, the camera."""
    poses, frames = run.poses, np.asarray(frames, dtype=int)
    terrain = terrain_faces(poses.blocks, poses.cylinders, poses.ramps, run.terrain_range_m)
    return {
        "title": run.title, "width": camera.width_px, "height": camera.height_px,
        "camera": {"azimuth": camera.azimuth_deg, "elevation": camera.elevation_deg, "distance": camera.distance_m},
        "focalRatio": camera.focal_px / camera.height_px, "viewHalfLength": VIEW_HALF_LENGTH_M,
        "targetHeight": TARGET_HEIGHT_M, "light": _rounded(LIGHT), "sky": f"rgb({','.join(str(round(255 * c)) for c in SKY)})",
        "bodies": list(poses.bodies), "pelvis": run.pelvis,
        "boxSize": _rounded(poses.box_size_m), "boxOffset": _rounded(poses.box_offset_m),
        "bodyColours": _rounded(body_colours(poses.bodies), 3), "boxFaces": BOX_FACES.tolist(),
        "time": _rounded(poses.time_s[frames], 3),
        "position": _base64_floats(poses.position_m[frames]), "quaternion": _base64_floats(poses.quaternion_xyzw[frames]),
        "captions": [run.caption(i) for i in frames],
        "terrain": [{"vertices": _base64_floats(layer.vertices), "starts": layer.starts.tolist(),
                     "colours": _rounded(layer.colours, 3), "normals": _rounded(layer.normals)} for layer in terrain],
    }


def write_page(run: Run, path, frames, camera: Camera = Camera()) -> int:
    """Write the page of ``frames`` of ``run``.

    Parameters
    ----------
    run : Run
    path : str or path-like
        The ``.html`` file.
    frames : sequence of int
        Indices into the run's poses.
    camera : Camera
        The first view and the canvas size.

    Returns
    -------
    int
        The page's size [bytes].
    """
    data = json.dumps(_page_data(run, frames, camera), separators=(",", ":")).replace("</", "<\\/")
    text = _PAGE.format(title=html.escape(run.title or "episode"), width=camera.width_px, height=camera.height_px,
                        data=data, script=VIEWER_JS)
    Path(path).write_text(text, encoding="utf-8")
    return len(text.encode("utf-8"))
