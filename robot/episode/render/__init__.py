"""Watching a run: the robot's bodies over the terrain, as an animation, stills and a page a browser plays.

An episode run with ``EpisodeConfig(record_poses=True)`` keeps every body's
world pose at every control period (:mod:`~robot.episode.render.poses`, the
``poses.npz`` format); ``falling-risk episode`` and ``falling-risk course``
write them beside the log. :func:`load_run` reads such a folder
(:mod:`~robot.episode.render.run`), and a frame is the terrain and the
robot's boxes as lit polygons seen by an orbit camera that follows the
pelvis (:mod:`~robot.episode.render.scene`), captioned with the time, gait,
mode, speed command and, for a course run, S(a) per gait.
:func:`write_animation` makes a GIF or an MP4 and :func:`write_stills` PNGs
with matplotlib (:mod:`~robot.episode.render.animation`); :func:`write_page`
a self-contained HTML page whose own script draws the same scene on a
canvas (:mod:`~robot.episode.render.page`, :mod:`~robot.episode.render.viewer`).
``falling-risk render RUN_DIR`` does it from the command line.
"""

from robot.episode.render.animation import ffmpeg_found, write_animation, write_stills
from robot.episode.render.page import write_page
from robot.episode.render.poses import PoseRecorder, Poses, load_poses, save_poses
from robot.episode.render.run import InvalidRunError, Run, load_run
from robot.episode.render.scene import Camera

__all__ = ["Camera", "InvalidRunError", "PoseRecorder", "Poses", "Run", "ffmpeg_found", "load_poses", "load_run",
           "save_poses", "write_animation", "write_page", "write_stills"]
