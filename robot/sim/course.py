"""Courses: a named, ordered list of terrain segments and a goal, kept as TOML.

A course file names the course, gives the goal distance along +x from the
start (x = 0, where the robot stands) and lists its segments in order, each
a ``[[segments]]`` table whose ``type`` is one of ``robot.sim.terrain``'s segment
kinds (``flat``, ``rough``, ``bumps``, ``steps``, ``slope``) and whose other
keys are that segment's parameters::

    name = "two_steps"
    goal_m = 2.0

    [[segments]]
    type = "flat"
    length_m = 1.0

    [[segments]]
    type = "steps"
    rises_m = [0.05, -0.05]
    treads_m = [0.3, 0.7]

Every value is checked on loading, and an error names its key, for example
``segments[1].treads_m[0]``. The bundled courses live in ``data/courses/``;
:func:`load_course` finds them by name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path

import tomli_w

from falling_risk.bundled import bundled_names, toml_file
from falling_risk.errors import InvalidInputError
from robot.sim.terrain import SEGMENT_TYPES, InvalidTerrainError, RoughGround, Terrain
from robot.tomlfile import load_toml


class InvalidCourseError(InvalidInputError):
    """A course file or value is not a usable course; the message names the key."""


@dataclass(frozen=True)
class Course:
    """Terrain segments laid from x = 0 along +x, and the distance the robot must reach.

    Parameters
    ----------
    name : str
    segments : sequence of terrain segments
        In walking order; the first starts at x = 0.
    goal_m : float
        The goal's distance from the start along +x; it lies on the course.
    description : str
        What the course is for, in a sentence or two.

    Examples
    --------
    >>> from robot.sim.terrain import Flat, Steps
    >>> course = Course("demo", (Flat(1.0), Steps((0.05,), (0.5,))), goal_m=1.5)
    >>> course.length_m
    1.5
    >>> float(course.terrain().height_at(1.2, 0.0))
    0.05
    """

    name: str
    segments: tuple
    goal_m: float
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "segments", tuple(self.segments))
        if not isinstance(self.name, str) or not self.name:
            raise InvalidCourseError(f"name: expected a non-empty string, got {self.name!r}")
        if not isinstance(self.description, str):
            raise InvalidCourseError(f"description: expected a string, got {self.description!r}")
        if not self.segments:
            raise InvalidCourseError("segments: a course needs at least one segment")
        try:
            Terrain.from_segments(self.segments)  # the ground must stay at or above z = 0
        except InvalidTerrainError as error:
            raise InvalidCourseError(str(error)) from None
        goal = self.goal_m
        if isinstance(goal, bool) or not isinstance(goal, (int, float)) or not 0 < goal <= self.length_m + 1e-9:
            raise InvalidCourseError(f"goal_m: must lie in (0, {self.length_m:g}] (the course's length), got {goal!r}")
        object.__setattr__(self, "goal_m", float(goal))

    @property
    def length_m(self) -> float:
        """The sum of the segments' lengths."""
        return math.fsum(s.length_m for s in self.segments)

    def terrain(self) -> Terrain:
        """The segments laid out from x = 0 (build the DART skeleton with ``terrain.build_skeleton``).

        Returns
        -------
        Terrain
            The ground of the whole course, heights in m.
        """
        return Terrain.from_segments(self.segments)

    @classmethod
    def from_dict(cls, data: Mapping) -> Course:
        """A course from a mapping shaped like the TOML file.

        Parameters
        ----------
        data : mapping
            ``name``, ``goal_m`` [m], optionally ``description``, and ``segments``: a list of tables, each with
            a ``type`` and that segment's parameters (see the module docstring).

        Returns
        -------
        Course

        Raises
        ------
        InvalidCourseError
            If a key is unknown or missing, or a value is not usable; the message names the key.
        """
        known = {"name", "goal_m", "description", "segments"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidCourseError(f"unknown keys {unknown}; known keys are {sorted(known)}")
        for key in ("name", "goal_m", "segments"):
            if key not in data:
                raise InvalidCourseError(f"{key}: missing")
        if not isinstance(data["segments"], list):
            raise InvalidCourseError(f"segments: expected a list of tables, got {data['segments']!r}")
        segments = [_segment(f"segments[{i}]", table) for i, table in enumerate(data["segments"])]
        return cls(data["name"], tuple(segments), data["goal_m"], data.get("description", ""))

    def to_dict(self) -> dict:
        """The course as plain TOML-ready data; :meth:`from_dict` reads it back.

        Returns
        -------
        dict
            ``name``, ``goal_m``, ``description`` (only when there is one) and ``segments``, a list of tables
            with each segment's ``type`` and parameters (tuples as lists).
        """
        segments = [{"type": s.kind, **_plain(asdict(s))} for s in self.segments]
        data = {"name": self.name, "goal_m": self.goal_m}
        if self.description:
            data["description"] = self.description
        return {**data, "segments": segments}

    @classmethod
    def from_toml(cls, path) -> Course:
        """Read a course file; errors name the file and the key.

        Parameters
        ----------
        path : str or os.PathLike
            A course TOML file.

        Returns
        -------
        Course

        Raises
        ------
        InvalidCourseError
            If the file cannot be read or parsed, or :meth:`from_dict` rejects it.
        """
        return load_toml(path, cls.from_dict, InvalidCourseError)

    def to_toml(self, path) -> None:
        """Write the course as TOML.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (replaced if it exists); :meth:`from_toml` reads it back.
        """
        Path(path).write_text(tomli_w.dumps(self.to_dict()), encoding="utf-8")


def _segment(where: str, table) -> object:
    if not isinstance(table, Mapping):
        raise InvalidCourseError(f"{where}: expected a table, got {table!r}")
    kind = table.get("type")
    if kind not in SEGMENT_TYPES:
        raise InvalidCourseError(f"{where}.type: expected one of {sorted(SEGMENT_TYPES)}, got {kind!r}")
    segment_type = SEGMENT_TYPES[kind]
    parameters = {k: v for k, v in table.items() if k != "type"}
    keys = {f.name: f for f in fields(segment_type)}
    unknown = sorted(set(parameters) - set(keys))
    if unknown:
        raise InvalidCourseError(f"{where}: unknown keys {unknown} for type {kind!r}; its keys are {sorted(keys)}")
    for key, f in keys.items():
        if key not in parameters and f.default is MISSING:
            raise InvalidCourseError(f"{where}.{key}: missing (type {kind!r} needs it)")
    try:
        return segment_type(**parameters)
    except InvalidTerrainError as error:
        raise InvalidCourseError(f"{where}.{error}") from None


def _plain(values: dict) -> dict:
    """Tuples as lists, for TOML."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def bundled_courses() -> list[str]:
    """Names of the bundled courses (``data/courses/``).

    Returns
    -------
    list of str
        File names without ``.toml``, sorted: the names :func:`load_course` takes.

    Examples
    --------
    >>> {"flat", "paper_experiment", "paper_simulation", "rough"} <= set(bundled_courses())
    True
    """
    return bundled_names("courses")


def load_course(name_or_path) -> Course:
    """A bundled course by name (``"paper_experiment"``), or a course file by path.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        The name of a bundled course (:func:`bundled_courses`), or the path of a course TOML file.

    Returns
    -------
    Course

    Raises
    ------
    InvalidCourseError
        If there is no such file or bundled course, or the file is not a usable course.

    Examples
    --------
    >>> course = load_course("paper_experiment")
    >>> course.goal_m, [s.kind for s in course.segments]
    (2.5, ['flat', 'rough', 'flat', 'steps', 'flat'])
    """
    return Course.from_toml(toml_file(name_or_path, "courses", InvalidCourseError))


def paper_cushions() -> RoughGround:
    """The cushion segment of the bundled ``paper_experiment`` course (0.6 m of sprung foam tiles, 8-12 mm).

    The trials that measure the biped, the laser and the transitions on the
    paper's cushions lay this segment, reseeded, between flat ground.

    Returns
    -------
    RoughGround
        The segment as the course file lays it (its seed 0).

    Examples
    --------
    >>> cushions = paper_cushions()
    >>> cushions.length_m, cushions.height_range_m, cushions.soft
    (0.6, (0.008, 0.012), True)
    """
    return next(s for s in load_course("paper_experiment").segments if isinstance(s, RoughGround))
