"""A run drawn with matplotlib (Agg, no display): an animated GIF (Pillow), an MP4 (ffmpeg, where found), stills.

Each frame paints :func:`~robot.episode.render.scene.draw_list` of the
terrain and the robot's boxes in one polygon collection, the camera
following the pelvis, with the run's title and the frame's caption (time,
gait, mode, speed command, S(a)) in the upper left corner. Frames go to
the GIF one by one (Pillow keeps them as palette images, a quarter of
their RGBA size), so a long run needs no more memory than its GIF's
frames. An animation's polygons are not antialiased, which halves the GIF:
at 640 x 400 px about 10 kB and 60 ms a frame, so at 10 frames per
simulated second the 93 s paper course is a 9 MB GIF drawn in a minute.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from falling_risk.progress import progress as progress_bar
from robot.episode.render.run import Run
from robot.episode.render.scene import SKY, Camera, body_colours, box_faces, draw_list, terrain_faces

FORMATS = ("gif", "mp4")  #: animation files, by suffix


def ffmpeg_found() -> bool:
    """Whether matplotlib can write MP4 here: ``ffmpeg`` on PATH (or where matplotlib is told it is).

    Returns
    -------
    bool
    """
    from matplotlib import animation

    return animation.writers.is_available("ffmpeg")


class FramePainter:
    """A figure of the camera's size that paints any frame of a run.

    Parameters
    ----------
    run : Run
    camera : Camera
        Its size is the image's.
    antialiased : bool
        Smooth edges; without, an animation's frames are half the size in a GIF.
    """

    def __init__(self, run: Run, camera: Camera, antialiased: bool = True):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import PolyCollection
        from matplotlib.figure import Figure

        self.run, self.camera = run, camera
        poses = run.poses
        self._terrain = terrain_faces(poses.blocks, poses.cylinders, poses.ramps, run.terrain_range_m)
        self._colours = body_colours(poses.bodies)
        self._targets = run.targets_m
        self.figure = Figure(figsize=(camera.width_px / 100, camera.height_px / 100), dpi=100, facecolor=SKY)
        self._canvas = FigureCanvasAgg(self.figure)
        ax = self.figure.add_axes((0, 0, 1, 1))
        ax.set_xlim(0, camera.width_px)
        ax.set_ylim(0, camera.height_px)
        ax.set_axis_off()
        self._collection = ax.add_collection(PolyCollection([], linewidths=0.4, antialiased=antialiased))
        size = max(7.0, camera.height_px / 45)
        ax.text(8, camera.height_px - 8, run.title, va="top", fontsize=size, fontweight="bold")
        self._caption = ax.text(8, camera.height_px - 10 - 1.8 * size, "", va="top", fontsize=size,
                                family="monospace")

    def paint(self, frame: int) -> None:
        """Draw one pose of the run on the figure.

        Parameters
        ----------
        frame : int
            An index into the run's poses.
        """
        target = self._targets[frame]
        robot = box_faces(self.run.poses.box_corners_m(frame), self._colours)
        polygons, colours = draw_list([*self._terrain, robot], self.camera, target)
        self._collection.set_verts(polygons)
        self._collection.set_facecolor(colours)
        self._collection.set_edgecolor(colours * 0.8)
        self._caption.set_text("\n".join(self.run.caption(frame)))

    def image(self, frame: int) -> np.ndarray:
        """One pose of the run as an image.

        Parameters
        ----------
        frame : int
            An index into the run's poses.

        Returns
        -------
        numpy.ndarray
            (height, width, 3) uint8 RGB.
        """
        self.paint(frame)
        self._canvas.draw()
        return np.asarray(self._canvas.buffer_rgba())[..., :3].copy()


def write_animation(run: Run, path, frames, fps: float, camera: Camera = Camera(), progress: bool = False) -> int:
    """Animate ``frames`` of ``run`` at ``fps`` frames per second: real time when one frame is 1/fps s apart.

    Parameters
    ----------
    run : Run
    path : str or path-like
        A ``.gif`` (Pillow) or an ``.mp4`` (ffmpeg; see :func:`ffmpeg_found`).
    frames : sequence of int
        Indices into the run's poses (:meth:`Run.frames`).
    fps : float
        Frames per second of playback.
    camera : Camera
        The view and the image size.
    progress : bool
        A bar over the frames, on a terminal.

    Returns
    -------
    int
        The number of frames written.

    Raises
    ------
    ValueError
        A path that ends neither in .gif nor in .mp4.
    """
    from PIL import Image

    path = Path(path)
    if path.suffix.lstrip(".") not in FORMATS:
        raise ValueError(f"{path}: expected a file ending in {' or '.join('.' + f for f in FORMATS)}")
    painter = FramePainter(run, camera, antialiased=False)
    bar = progress_bar(frames, desc=path.name, unit="frame", enabled=progress)
    if path.suffix == ".gif":
        images = (Image.fromarray(painter.image(i)) for i in bar)
        next(images).save(path, save_all=True, append_images=images, duration=round(1000 / fps), loop=0)
    else:
        from matplotlib.animation import FFMpegWriter

        writer = FFMpegWriter(fps=fps)
        with writer.saving(painter.figure, str(path), dpi=100):
            for i in bar:
                painter.paint(i)
                writer.grab_frame()
    bar.close()
    return len(frames)


def write_stills(run: Run, times_s, folder, name: str = "frame", camera: Camera = Camera()) -> list[Path]:
    """One PNG of ``run`` at each of ``times_s``: ``folder/NAME_<time>s.png``.

    Parameters
    ----------
    run : Run
    times_s : sequence of float
        Times within the run [s]; each still shows the pose nearest to it.
    folder : str or path-like
    name : str
        The files' prefix.
    camera : Camera

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of ``times_s``.
    """
    from PIL import Image

    frames = [run.nearest(t) for t in times_s]
    painter = FramePainter(run, camera)
    paths = []
    for frame in frames:
        path = Path(folder) / f"{name}_{run.poses.time_s[frame]:06.2f}s.png"
        Image.fromarray(painter.image(frame)).quantize(colors=128).save(path, optimize=True)
        paths.append(path)
    return paths
