"""The robot's body poses over an episode, and what it takes to draw them: the ``poses.npz`` format.

With ``EpisodeConfig(record_poses=True)`` the episode's log step reads every
body's world pose once a control period (20 ms), beside its log row; the
boxes the bodies are drawn as (their sizes and offsets, from the skeleton's
shape nodes) and the terrain's solids are read once. Reading them does not
change the simulation: an episode's log is the same, bit for bit, with and
without poses.

``poses.npz`` (:func:`save_poses`, :func:`load_poses`; numpy's compressed
archive, no pickles) holds, for T control periods and the robot's B bodies (46,
the pads' included):

========================  =============  ===================================================
key                       shape, dtype   what
========================  =============  ===================================================
``format_version``        (), int        :data:`FORMAT_VERSION`
``time_s``                (T,), float64  the log rows' times [s]
``bodies``                (B,), str      body names, in the skeleton's order
``position_m``            (T, B, 3) f4   each body frame's origin, world frame [m]
``quaternion_xyzw``       (T, B, 4) f4   each body frame's orientation, scalar last
``box_size_m``            (B, 3) f8      each body's box, in its frame [m]
``box_offset_m``          (B, 3) f8      the box centre in the body frame [m]
``blocks``                (n, 7) f8      the terrain's boxes (:class:`robot.sim.terrain.Terrain`)
``cylinders``             (n, 6) f8      its cylinders
``ramps``                 (n, 5) f8      its ramps
========================  =============  ===================================================

That is 840 bytes a control period, 42 kB per simulated second in memory;
numpy's zip compression makes it 21-26 kB per simulated second in the file
(2.3 MB for the 93 s paper course, whose log is 0.85 MB).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from falling_risk.errors import InvalidInputError

FORMAT_VERSION = 1
POSES_FILE = "poses.npz"  #: its name in a run folder, beside the log
_POSE_DTYPE = np.float32  # 0.1 um at 2.5 m from the origin: plenty for drawing, half the size
_TERRAIN_COLUMNS = {"blocks": 7, "cylinders": 6, "ramps": 5}


class InvalidPosesError(InvalidInputError):
    """A poses file or array that cannot be drawn; the message names the file and the key."""


@dataclass(frozen=True, eq=False)
class Poses:
    """Every body's world pose at every control period of an episode, its boxes and the terrain.

    Parameters
    ----------
    time_s : numpy.ndarray
        (T,) the times [s] of the log rows.
    bodies : tuple of str
        The B body names.
    position_m : numpy.ndarray
        (T, B, 3) each body frame's origin in the world frame [m].
    quaternion_xyzw : numpy.ndarray
        (T, B, 4) each body frame's orientation, a unit quaternion, scalar last.
    box_size_m : numpy.ndarray
        (B, 3) each body's box, along its frame's axes [m].
    box_offset_m : numpy.ndarray
        (B, 3) the box centre in the body frame [m].
    blocks, cylinders, ramps : numpy.ndarray
        The terrain's solids, as :class:`robot.sim.terrain.Terrain` holds them.

    Raises
    ------
    InvalidPosesError
        An array of the wrong shape, named.
    """

    time_s: np.ndarray
    bodies: tuple
    position_m: np.ndarray
    quaternion_xyzw: np.ndarray
    box_size_m: np.ndarray
    box_offset_m: np.ndarray
    blocks: np.ndarray
    cylinders: np.ndarray
    ramps: np.ndarray

    def __post_init__(self):
        frames, bodies = len(self.time_s), len(self.bodies)
        expected = {"time_s": (frames,), "position_m": (frames, bodies, 3), "quaternion_xyzw": (frames, bodies, 4),
                    "box_size_m": (bodies, 3), "box_offset_m": (bodies, 3)}
        for key, shape in expected.items():
            if np.shape(getattr(self, key)) != shape:
                raise InvalidPosesError(f"{key}: expected shape {shape}, got {np.shape(getattr(self, key))}")
        for key, columns in _TERRAIN_COLUMNS.items():
            if np.ndim(getattr(self, key)) != 2 or np.shape(getattr(self, key))[1] != columns:
                raise InvalidPosesError(f"{key}: expected {columns} columns, got shape {np.shape(getattr(self, key))}")
        if frames == 0:
            raise InvalidPosesError("time_s: no poses (an episode of no control period)")

    def box_corners_m(self, frame: int) -> np.ndarray:
        """The corners of every body's box at one frame, world frame.

        Parameters
        ----------
        frame : int
            An index into :attr:`time_s`.

        Returns
        -------
        numpy.ndarray
            (B, 8, 3); corner ``4 i + 2 j + k`` lies at the box's low (0) or high (1) x, y, z
            for i, j, k.
        """
        local = self.box_offset_m[:, None, :] + _CORNER_SIGNS[None] * self.box_size_m[:, None, :]
        rotations = Rotation.from_quat(self.quaternion_xyzw[frame].astype(float)).as_matrix()  # body to world
        return np.einsum("bij,bkj->bki", rotations, local) + self.position_m[frame][:, None, :]


#: The unit box's corners, corner 4 i + 2 j + k at (i, j, k) - 1/2.
_CORNER_SIGNS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float) - 0.5


class PoseRecorder:
    """Reads a skeleton's body poses, one call a control period, and gives them as :class:`Poses`.

    Parameters
    ----------
    skeleton : dartpy.dynamics.Skeleton
        The simulated robot; every body's first shape node is its box (:mod:`robot.sim.body`; a pad's
        second is the sphere it touches the ground with, not drawn).
    """

    def __init__(self, skeleton):
        self._bodies = [skeleton.getBodyNode(i) for i in range(skeleton.getNumBodyNodes())]
        nodes = [body.getShapeNodes()[0] for body in self._bodies]
        self._box_size_m = np.array([node.getShape().getSize() for node in nodes], dtype=float)
        self._box_offset_m = np.array([node.getRelativeTranslation() for node in nodes], dtype=float)
        self._time_s: list[float] = []
        self._transforms: list[list[np.ndarray]] = []

    def record(self, time_s: float) -> None:
        """Read every body's world transform now (it changes nothing in the simulation).

        Parameters
        ----------
        time_s : float
            The simulated time [s], the log row's.
        """
        self._time_s.append(time_s)
        self._transforms.append([body.getTransform().matrix() for body in self._bodies])

    def poses(self, terrain) -> Poses:
        """What has been recorded, with the boxes and ``terrain``'s solids.

        Parameters
        ----------
        terrain : robot.sim.terrain.Terrain
            The episode's terrain.

        Returns
        -------
        Poses
        """
        transforms = np.array(self._transforms, dtype=float).reshape(len(self._time_s), len(self._bodies), 4, 4)
        quaternions = Rotation.from_matrix(transforms[..., :3, :3].reshape(-1, 3, 3)).as_quat()
        return Poses(np.array(self._time_s), tuple(body.getName() for body in self._bodies),
                     transforms[..., :3, 3].astype(_POSE_DTYPE), quaternions.reshape(transforms.shape[:2] + (4,))
                     .astype(_POSE_DTYPE), self._box_size_m, self._box_offset_m, terrain.blocks, terrain.cylinders,
                     terrain.ramps)


def save_poses(poses: Poses, path) -> None:
    """Write ``poses`` to ``path`` (``poses.npz``: see the module's table).

    Parameters
    ----------
    poses : Poses
    path : str or path-like
        The file to write; numpy adds ``.npz`` if it lacks it.
    """
    arrays = {f.name: np.asarray(getattr(poses, f.name)) for f in fields(poses)}
    np.savez_compressed(path, format_version=FORMAT_VERSION, **arrays)


def load_poses(path) -> Poses:
    """Read a file that :func:`save_poses` wrote.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Poses

    Raises
    ------
    InvalidPosesError
        Not a poses file, another format version, a key missing or of the wrong shape (named with the file).
    FileNotFoundError
        No file at ``path``.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            found = {key: archive[key] for key in archive.files}
    except (zipfile.BadZipFile, ValueError, EOFError) as error:
        raise InvalidPosesError(f"{path}: not a poses file ({error})") from None
    version = found.pop("format_version", None)
    if version is None or int(version) != FORMAT_VERSION:
        raise InvalidPosesError(f"{path}: format_version: expected {FORMAT_VERSION}, got {version}")
    missing = [f.name for f in fields(Poses) if f.name not in found]
    if missing:
        raise InvalidPosesError(f"{path}: missing {', '.join(missing)}")
    try:
        return Poses(**{f.name: found[f.name] for f in fields(Poses)} | {"bodies": tuple(found["bodies"].tolist())})
    except InvalidPosesError as error:
        raise InvalidPosesError(f"{path}: {error}") from None
