"""A folder written by ``falling-risk episode`` or ``falling-risk course``, read for drawing.

It holds the poses (``poses.npz``), the log (``episode.parquet`` or
``log.parquet``), for a course run the decisions (``decisions.parquet``,
with S(a) per gait) and the summary (``summary.json``). :class:`Run` gives
what every frame shows: the poses, and the gait, mode, speed command and
the latest S(a) of each gait at that time.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from falling_risk.errors import InvalidInputError
from robot.episode.render.poses import POSES_FILE, Poses, load_poses
from robot.episode.render.scene import TARGET_HEIGHT_M, VIEW_HALF_LENGTH_M
from robot.gait.switcher import WALKING

LOG_FILES = ("episode.parquet", "log.parquet")  #: the log's name from ``falling-risk episode``, ``course``
DECISIONS_FILE = "decisions.parquet"
SUMMARY_FILE = "summary.json"


class InvalidRunError(InvalidInputError):
    """A run folder, or a part of it, that cannot be drawn; the message names the folder or the value."""


@dataclass(frozen=True, eq=False)
class Run:
    """An episode to draw: its poses and, for every pose, what the overlay says.

    Parameters
    ----------
    poses : Poses
    status : pandas.DataFrame
        One row per pose: ``time_s``, ``gait``, ``mode``, ``speed_cmd_mps``, ``next_gait`` (the gait it walks in
        next, after a stop and a transition; NaN if the run ends first) and, for a course run, ``risk_<gait>`` per
        gait (S(a) at the latest decision; NaN before the first).
    title : str
        The course and how the episode ended.
    """

    poses: Poses
    status: pd.DataFrame
    title: str = ""

    @property
    def risk_gaits(self) -> list[str]:
        """The gaits whose S(a) the status holds (none for a fixed-gait episode)."""
        return [c.removeprefix("risk_") for c in self.status.columns if c.startswith("risk_")]

    @property
    def control_rate_hz(self) -> float:
        """Poses per simulated second."""
        times = self.poses.time_s
        return (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 50.0  # one pose: 20 ms

    def frames(self, fps: float, start_s: float = 0.0, end_s: float | None = None) -> np.ndarray:
        """The poses to draw: every one that ``fps`` frames per simulated second take, in [start_s, end_s].

        Parameters
        ----------
        fps : float
            Frames per simulated second; at most :attr:`control_rate_hz`.
        start_s : float
            The window's start [s].
        end_s : float, optional
            Its end [s]; the run's last pose by default.

        Returns
        -------
        numpy.ndarray
            Indices into the poses.

        Raises
        ------
        InvalidRunError
            An fps above the control rate, or a window that holds no pose, named with the run's times.
        """
        rate = self.control_rate_hz
        if not 0 < fps <= rate + 1e-9:
            raise InvalidRunError(f"fps: expected a frame rate in (0, {rate:g}] (one frame per pose at most), "
                                  f"got {fps:g}")
        times = self.poses.time_s
        end_s = times[-1] if end_s is None else end_s
        inside = np.flatnonzero((times >= start_s - 1e-9) & (times <= end_s + 1e-9))
        if end_s < start_s or len(inside) == 0:
            raise InvalidRunError(f"start {start_s:g} s, end {end_s:g} s: no pose in that window (the run has "
                                  f"poses from {times[0]:g} to {times[-1]:g} s)")
        return inside[::max(1, round(rate / fps))]

    def nearest(self, time_s: float) -> int:
        """The pose nearest to a time.

        Parameters
        ----------
        time_s : float
            Within the run's poses, to half a control period.

        Returns
        -------
        int
            An index into the poses.

        Raises
        ------
        InvalidRunError
            A time outside the run.
        """
        times = self.poses.time_s
        half = 0.5 / self.control_rate_hz
        if not times[0] - half <= time_s <= times[-1] + half:
            raise InvalidRunError(f"frame at {time_s:g} s: outside the run ({times[0]:g} to {times[-1]:g} s)")
        return int(np.argmin(np.abs(times - time_s)))

    @property
    def pelvis(self) -> int:
        """The pelvis's index among the bodies, which the camera follows."""
        return self.poses.bodies.index("pelvis") if "pelvis" in self.poses.bodies else 0

    @property
    def targets_m(self) -> np.ndarray:
        """(T, 3) what the camera looks at in each frame: the pelvis's x, y = 0,
        :data:`~robot.episode.render.scene.TARGET_HEIGHT_M`."""
        x = self.poses.position_m[:, self.pelvis, 0].astype(float)
        return np.column_stack([x, np.zeros_like(x), np.full_like(x, TARGET_HEIGHT_M)])

    @property
    def terrain_range_m(self) -> tuple[float, float]:
        """The stretch of terrain any frame may show: the pelvis's x range and a view's length either side."""
        x = self.targets_m[:, 0]
        return float(x.min()) - VIEW_HALF_LENGTH_M, float(x.max()) + VIEW_HALF_LENGTH_M

    def caption(self, frame: int) -> list[str]:
        """The overlay's lines at one frame: time, gait, mode and speed, and S(a) per gait for a course run.

        Parameters
        ----------
        frame : int
            An index into the poses.

        Returns
        -------
        list of str
        """
        row = self.status.iloc[frame]
        ahead = row["next_gait"]
        gait = row["gait"] if pd.isna(ahead) or ahead == row["gait"] else f"{row['gait']} -> {ahead}"
        lines = [f"t = {row['time_s']:.2f} s   {gait} ({row['mode']})   {row['speed_cmd_mps']:.3f} m/s"]
        if self.risk_gaits:
            lines.append("   ".join(f"S({g}) = {_number(row[f'risk_{g}'])}" for g in self.risk_gaits))
        return lines


def _number(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.2f}"


def load_run(folder) -> Run:
    """Read a run folder for drawing.

    Parameters
    ----------
    folder : str or path-like
        Written by ``falling-risk episode`` or ``falling-risk course``.

    Returns
    -------
    Run

    Raises
    ------
    InvalidRunError
        No such folder, no poses or no log in it, or a log that does not match the poses.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InvalidRunError(f"{folder}: no such folder")
    if not (folder / POSES_FILE).is_file():
        raise InvalidRunError(f"{folder}: no {POSES_FILE} (`falling-risk episode` and `falling-risk course` "
                              "write one beside the log)")
    logs = [folder / name for name in LOG_FILES if (folder / name).is_file()]
    if not logs:
        raise InvalidRunError(f"{folder}: no log ({' or '.join(LOG_FILES)})")
    poses = load_poses(folder / POSES_FILE)
    log = pd.read_parquet(logs[0], columns=["time_s", "gait", "mode", "speed_cmd_mps"])
    if len(log) != len(poses.time_s) or not np.allclose(log["time_s"], poses.time_s, atol=1e-9):
        raise InvalidRunError(f"{logs[0]}: {len(log)} rows do not match the {len(poses.time_s)} poses of "
                              f"{folder / POSES_FILE}")
    status = log.reset_index(drop=True)
    status["next_gait"] = status["gait"].where(status["mode"] == WALKING).bfill()
    if (folder / DECISIONS_FILE).is_file():
        decisions = pd.read_parquet(folder / DECISIONS_FILE)
        risks = ["time_s", *(c for c in decisions.columns if c.startswith("risk_"))]
        if len(risks) > 1:
            status = pd.merge_asof(status, decisions[risks].sort_values("time_s"), on="time_s")
    return Run(poses, status, _title(folder / SUMMARY_FILE))


def _title(path: Path) -> str:
    """The course and the outcome, from the summary when there is one."""
    if not path.is_file():
        return ""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise InvalidRunError(f"{path}: not JSON ({error})") from None
    return f"{summary.get('course', '')}: {summary.get('outcome', '')} at {summary.get('time_s', 0):.1f} s".strip()
