"""The conditions of a campaign's episodes: seeded distributions from a TOML file.

A campaign config (``data/campaigns/default.toml`` documents every key)
describes a distribution of episode conditions: the course (a flat lead, at
least 2 cm longer than the robot's start pose reaches for the gait drawn, one
terrain segment of a kind drawn by weight, a flat run-out, one friction for
all of it), the gait, the commanded speed (with, by chance, one change of
speed within the episode), pushes on the torso (how many, how hard, which
way, when, for how long) and the sensor noise. A value in the file is

* a number: that value for every episode;
* ``[low, high]``: uniform in that interval (for a count, an integer in it,
  both ends included);
* a table of weights (``[gait]``, ``[course.terrain]``): a choice, with
  probability proportional to the weight.

:func:`episode_conditions` draws episode i's conditions from
``numpy.random.default_rng([seed, i, part])``, one generator per part
(course, gait and speed, pushes, noise, model errors). So they are a pure function of the
config and i: any episode regenerates alone, whatever ran before it, and a
change to one part's distribution leaves the other parts' draws as they were.

Model errors are drawn too (``[model]``, their own generator): every
body's mass and inertia scaled, the torso's centre of mass moved forward and
sideways, the servos' gain scaled (:class:`robot.sim.body.BodyErrors`). The
defaults are none, so a config without a ``[model]`` table draws what it
drew before. Link lengths are not varied.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from falling_risk.bundled import bundled_names, toml_file
from falling_risk.errors import InvalidInputError
from robot.episode.measurements import SensorNoise
from robot.episode.runner import EpisodeConfig, start_front_m
from robot.gait.switcher import MAX_SPEED_MPS
from robot.sim.body import BodyErrors, build_robot
from robot.sim.course import Course
from robot.sim.terrain import Bumps, Flat, InvalidTerrainError, RoughGround, Slope, Steps
from robot.sim.world import Push
from robot.tomlfile import load_toml

TERRAINS = ("flat", "rough", "bumps", "steps", "slope")
#: Width [m] of the strip the rough boxes lie in: RoughGround's.
ROUGH_WIDTH_M = RoughGround.width_m
#: Index of each part's generator, the third number of its seed.
_COURSE, _MOTION, _PUSHES, _NOISE, _MODEL = range(5)
#: Flat ground the lead keeps beyond the robot's limb ends as it starts [m] (``robot.episode.runner.start_front_m``).
START_CLEARANCE_M = 0.02

# kind, default (None: required); kinds: text, seed (int >= 0), count (int >= 1), seconds (> 0),
# range (a number or [low, high], >= 0), positive (a range > 0), signed (a range, any sign),
# integers (a count range >= 0), probability, weights (a table over the named choices), flag (true or false).
SCHEMA: dict[str, tuple[str, object]] = {
    "name": ("text", None),
    "description": ("text", ""),
    "seed": ("seed", None),
    "episodes": ("count", None),
    "batch_episodes": ("count", 8),
    "duration_s": ("seconds", 20.0),
    "same_distance": ("flag", False),
    "course.lead_m": ("positive", 0.5),
    "course.tail_m": ("positive", 1.0),
    "course.friction": ("range", [0.6, 1.0]),
    "course.terrain": ("weights", {t: 1.0 for t in TERRAINS}),
    "course.flat.length_m": ("positive", [1.0, 2.0]),
    "course.rough.length_m": ("positive", [1.0, 2.0]),
    "course.rough.height_m": ("positive", [0.005, 0.02]),
    "course.rough.size_m": ("positive", [0.10, 0.25]),
    "course.rough.density_per_m2": ("range", [10.0, 40.0]),
    "course.rough.soft_probability": ("probability", 0.0),
    "course.bumps.length_m": ("positive", [1.5, 2.0]),
    "course.bumps.count": ("integers", [1, 3]),
    "course.bumps.height_m": ("positive", [0.005, 0.02]),
    "course.bumps.diameter_m": ("positive", [0.3, 0.5]),
    "course.steps.rise_m": ("positive", [0.01, 0.05]),
    "course.steps.tread_m": ("positive", [0.3, 0.6]),
    "course.slope.angle_rad": ("positive", [0.02, 0.10]),
    "course.slope.ramp_m": ("positive", [0.5, 1.0]),
    "course.slope.top_m": ("range", [0.0, 0.5]),
    "gait": ("weights", {"biped": 3.0, "quadruped": 1.0}),
    "speed.biped_mps": ("range", [0.04, 0.10]),
    "speed.quadruped_mps": ("range", [0.02, 0.05]),
    "speed.change_probability": ("probability", 0.5),
    "speed.change_at_s": ("range", [5.0, 15.0]),
    "pushes.count": ("integers", [0, 2]),
    "pushes.force_n": ("range", [20.0, 80.0]),
    "pushes.direction_rad": ("signed", [-math.pi, math.pi]),
    "pushes.start_s": ("range", [1.0, 18.0]),
    "pushes.duration_s": ("positive", [0.1, 0.3]),
    "pushes.body": ("text", "torso"),
    "noise.zmp_m": ("range", [0.001, 0.004]),
    "noise.cog_m": ("range", [0.001, 0.004]),
    "noise.tilt_rad": ("range", [0.001, 0.004]),
    "noise.rate_rad_s": ("range", [0.005, 0.02]),
    "noise.laser_m": ("range", [0.0, 0.005]),
    "model.mass_scale": ("positive", 1.0),
    "model.torso_com_x_m": ("signed", 0.0),
    "model.torso_com_y_m": ("signed", 0.0),
    "model.servo_gain_scale": ("positive", 1.0),
}
_CHOICES = {"course.terrain": TERRAINS, "gait": tuple(MAX_SPEED_MPS)}


class InvalidCampaignError(InvalidInputError):
    """A campaign config is not usable; the message names the key and the value."""


class CampaignConfig:
    """A checked campaign config: every key of :data:`SCHEMA`, defaults filled in.

    ``values`` maps dotted keys (``"course.rough.height_m"``) to plain,
    JSON-ready values (ranges as ``[low, high]``), so two configs compare
    key by key (:meth:`differences`).

    Parameters
    ----------
    values : mapping
        Every dotted key of :data:`SCHEMA` to its value, already checked and in plain form, as
        :meth:`from_dict` makes them (which is how to make a config from a TOML-shaped mapping).

    Examples
    --------
    >>> config = CampaignConfig.from_dict({"name": "demo", "seed": 1, "episodes": 4})
    >>> config.values["course.rough.height_m"], config.batch_episodes
    ([0.005, 0.02], 8)
    >>> CampaignConfig.from_dict({"name": "demo", "seed": 1, "episodes": 4, "speed": {"biped_mps": -1}})
    Traceback (most recent call last):
    ...
    learning.campaign.conditions.InvalidCampaignError: speed.biped_mps: expected a number >= 0 or [low, high] with low <= high, both >= 0, got -1
    """

    def __init__(self, values: Mapping):
        self.values = dict(values)

    @property
    def name(self) -> str:
        """The campaign's name."""
        return self.values["name"]

    @property
    def episodes(self) -> int:
        """How many episodes the campaign runs."""
        return self.values["episodes"]

    @property
    def batch_episodes(self) -> int:
        """How many episodes each batch file holds (the last may hold fewer)."""
        return self.values["batch_episodes"]

    @classmethod
    def from_dict(cls, data: Mapping) -> CampaignConfig:
        """A config from a mapping shaped like the TOML file; errors name the dotted key.

        Parameters
        ----------
        data : mapping
            Nested tables as in a campaign TOML file (``data/campaigns/default.toml`` documents every key);
            a missing key takes its default, but ``name``, ``seed`` and ``episodes`` are required.

        Returns
        -------
        CampaignConfig

        Raises
        ------
        InvalidCampaignError
            If a key is unknown or missing, a value is out of its range, or values contradict each other.
        """
        flat = _flatten(data)
        unknown = sorted(set(flat) - set(SCHEMA))
        if unknown:
            raise InvalidCampaignError(f"unknown keys {unknown}; known keys are {sorted(SCHEMA)}")
        values = {}
        for key, (kind, default) in SCHEMA.items():
            if key not in flat and default is None:
                raise InvalidCampaignError(f"{key}: missing")
            values[key] = _check(key, kind, flat.get(key, default))
        _check_consistent(values)
        return cls(json.loads(json.dumps(values)))

    @classmethod
    def from_stored(cls, values: Mapping) -> CampaignConfig:
        """The config a campaign directory's manifest stored (its :attr:`values`), keys added since at their defaults.

        A key's default draws what was drawn before the key existed (foam on rough ground, model errors:
        none), so a campaign made before it resumes as the same campaign.

        Parameters
        ----------
        values : mapping
            Dotted key -> plain value, as :attr:`values` gave them when the manifest was written.

        Returns
        -------
        CampaignConfig

        Examples
        --------
        >>> stored = dict(load_campaign_config("tiny").values)
        >>> del stored["course.rough.soft_probability"]
        >>> CampaignConfig.from_stored(stored).differences(load_campaign_config("tiny"))
        []
        """
        added = {key: _check(key, kind, default) for key, (kind, default) in SCHEMA.items()
                 if key not in values and default is not None}
        return cls(json.loads(json.dumps({**values, **added})))

    @classmethod
    def from_toml(cls, path) -> CampaignConfig:
        """Read a campaign file; errors name the file and the key.

        Parameters
        ----------
        path : str or os.PathLike
            A campaign TOML file.

        Returns
        -------
        CampaignConfig

        Raises
        ------
        InvalidCampaignError
            If the file cannot be read or parsed, or :meth:`from_dict` rejects it.
        """
        return load_toml(path, cls.from_dict, InvalidCampaignError)

    def to_dict(self) -> dict:
        """The config as nested tables, as a TOML file holds it (every default filled in).

        Returns
        -------
        dict
            Table name to table or value; :meth:`from_dict` reads it back.
        """
        return _nest(self.values)

    def updated(self, changes: Mapping) -> CampaignConfig:
        """This config with some dotted keys changed, checked again (for tests and benchmarks).

        Parameters
        ----------
        changes : mapping
            Dotted key (``"course.rough.height_m"``) to its new value, in the file's form.

        Returns
        -------
        CampaignConfig
            A new config; this one is left as it is.

        Raises
        ------
        InvalidCampaignError
            If a changed value is not usable.
        """
        return CampaignConfig.from_dict(_nest({**self.values, **changes}))

    def differences(self, other: CampaignConfig) -> list[str]:
        """``"key: this value != other value"`` for every key where the two differ.

        Parameters
        ----------
        other : CampaignConfig
            The config to compare with.

        Returns
        -------
        list of str
            One line per differing dotted key, sorted by key; empty when the configs are equal.
        """
        return [f"{key}: {self.values.get(key)!r} != {other.values.get(key)!r}"
                for key in sorted(set(self.values) | set(other.values))
                if self.values.get(key) != other.values.get(key)]


def bundled_campaigns() -> list[str]:
    """Names of the bundled campaign configs (``data/campaigns/``).

    Examples
    --------
    >>> {"tiny", "default"} <= set(bundled_campaigns())
    True
    """
    return bundled_names("campaigns")


def load_campaign_config(name_or_path) -> CampaignConfig:
    """A bundled campaign by name (``"tiny"``, ``"default"``) or a campaign file by path.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        The name of a bundled campaign (:func:`bundled_campaigns`), or the path of a campaign TOML file.

    Returns
    -------
    CampaignConfig

    Raises
    ------
    InvalidCampaignError
        If there is no such file or bundled campaign, or the file is not a usable config.
    """
    return CampaignConfig.from_toml(toml_file(name_or_path, "campaigns", InvalidCampaignError))


def _flatten(data: Mapping, prefix: str = "") -> dict:
    """Dotted keys; a table that is a value of its own (weights) stays a table."""
    flat = {}
    for key, value in data.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and SCHEMA.get(dotted, ("",))[0] != "weights":
            flat.update(_flatten(value, f"{dotted}."))
        else:
            flat[dotted] = value
    return flat


def _nest(values: Mapping) -> dict:
    nested: dict = {}
    for key, value in values.items():
        *tables, last = key.split(".")
        table = nested
        for name in tables:
            table = table.setdefault(name, {})
        table[last] = value
    return nested


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _check(key: str, kind: str, value):
    """``value`` in its plain form, or raise naming ``key``."""
    if kind == "text":
        if not isinstance(value, str) or (key == "name" and not value):
            raise InvalidCampaignError(f"{key}: expected a{' non-empty' if key == 'name' else ''} string, got {value!r}")
        return value
    if kind in ("seed", "count"):
        low = 0 if kind == "seed" else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise InvalidCampaignError(f"{key}: expected an integer >= {low}, got {value!r}")
        return value
    if kind == "flag":
        if not isinstance(value, bool):
            raise InvalidCampaignError(f"{key}: expected true or false, got {value!r}")
        return value
    if kind in ("seconds", "probability"):
        ok = _is_number(value) and (0 < value if kind == "seconds" else 0 <= value <= 1)
        if not ok:
            expected = "a number of seconds > 0" if kind == "seconds" else "a probability in [0, 1]"
            raise InvalidCampaignError(f"{key}: expected {expected}, got {value!r}")
        return float(value)
    if kind == "weights":
        choices = _CHOICES[key]
        if not isinstance(value, Mapping) or not value:
            raise InvalidCampaignError(f"{key}: expected a table of weights over {list(choices)}, got {value!r}")
        unknown = sorted(set(value) - set(choices))
        if unknown:
            raise InvalidCampaignError(f"{key}: unknown choices {unknown}; the choices are {list(choices)}")
        for name, weight in value.items():
            if not (_is_number(weight) and weight >= 0):
                raise InvalidCampaignError(f"{key}.{name}: expected a weight >= 0, got {weight!r}")
        if sum(value.values()) <= 0:
            raise InvalidCampaignError(f"{key}: at least one weight must be > 0, got {dict(value)!r}")
        return {name: float(value.get(name, 0.0)) for name in choices}
    pair = [value, value] if _is_number(value) else value  # a range: one number, or [low, high]
    integers = kind == "integers"
    floor = {"range": ">= 0", "integers": ">= 0", "positive": "> 0", "signed": ""}[kind]
    well_formed = (isinstance(pair, list) and len(pair) == 2 and all(_is_number(v) for v in pair)
                   and pair[0] <= pair[1] and (not integers or all(isinstance(v, int) for v in pair)))
    if not well_formed or (floor == ">= 0" and pair[0] < 0) or (floor == "> 0" and pair[0] <= 0):
        bound = f" {floor}" if floor else ""
        raise InvalidCampaignError(f"{key}: expected {'an integer' if integers else 'a number'}{bound} or "
                                   f"[low, high] with low <= high{', both' + bound if floor else ''}, got {value!r}")
    return [int(v) for v in pair] if integers else [float(v) for v in pair]


def _check_consistent(values: dict) -> None:
    """What no single key shows: speeds a walker cannot take, boxes that do not fit, an unknown body."""
    for gait, top in MAX_SPEED_MPS.items():
        high = values[f"speed.{gait}_mps"][1]
        if values["gait"][gait] > 0 and high > top:
            raise InvalidCampaignError(f"speed.{gait}_mps: the {gait} walker takes at most {top:g} m/s, got {high:g}")
    if values["course.rough.size_m"][1] > min(values["course.rough.length_m"][0], ROUGH_WIDTH_M):
        raise InvalidCampaignError(
            f"course.rough.size_m: boxes up to {values['course.rough.size_m'][1]:g} m do not fit a segment of "
            f"{values['course.rough.length_m'][0]:g} m (the least of course.rough.length_m) x {ROUGH_WIDTH_M:g} m")
    fit = values["course.bumps.length_m"][0] / max(values["course.bumps.count"][1], 1)
    if values["course.bumps.diameter_m"][1] > fit:
        raise InvalidCampaignError(
            f"course.bumps.diameter_m: up to {values['course.bumps.count'][1]} bumps of "
            f"{values['course.bumps.diameter_m'][1]:g} m do not fit side by side in "
            f"{values['course.bumps.length_m'][0]:g} m (the least of course.bumps.length_m)")
    skeleton = build_robot().skeleton
    bodies = sorted(skeleton.getBodyNode(i).getName() for i in range(skeleton.getNumBodyNodes()))
    if values["pushes.body"] not in bodies:
        raise InvalidCampaignError(f"pushes.body: no body {values['pushes.body']!r} on the robot; its bodies are {bodies}")


@dataclass(frozen=True)
class SpeedChange:
    """A speed command [m/s] that changes once, at ``at_s`` (never when ``at_s`` is None).

    A picklable callable, so that an episode config carrying it travels to a
    worker process (a lambda does not).

    Examples
    --------
    >>> speed = SpeedChange(0.04, 0.08, at_s=5.0)
    >>> speed(4.9), speed(5.0)
    (0.04, 0.08)
    """

    before_mps: float
    after_mps: float
    at_s: float | None = None

    def __call__(self, time_s: float) -> float:
        return self.before_mps if self.at_s is None or time_s < self.at_s else self.after_mps


@dataclass(frozen=True)
class Conditions:
    """Everything that makes episode ``episode`` of a campaign what it is.

    Parameters
    ----------
    episode : int
        The episode's index in the campaign.
    seed : int
        The episode's simulation seed (sensor noise and rough ground), drawn from the config's seed.
    gait : str
        The gait the robot walks in.
    course : Course
        The course: a flat lead, one drawn terrain segment, a flat run-out.
    speed : SpeedChange
        The commanded speed [m/s] over time.
    pushes : tuple of Push
        The pushes on the body, in order of their start time.
    noise : SensorNoise
        The standard deviations of the noise on x1..x4.
    laser_noise_m : float
        The standard deviation of the laser's ranges [m].
    duration_s : float
        The longest simulated time [s].
    body_errors : BodyErrors
        How the simulated body differs from the one the controllers assume.
    """

    episode: int
    seed: int
    gait: str
    course: Course
    speed: SpeedChange
    pushes: tuple[Push, ...]
    noise: SensorNoise
    laser_noise_m: float
    duration_s: float
    body_errors: BodyErrors = BodyErrors()

    def episode_config(self) -> EpisodeConfig:
        """The :class:`robot.episode.EpisodeConfig` to simulate.

        Returns
        -------
        EpisodeConfig
            The course, gait, speed, seed, duration, noise, pushes and body errors of these conditions.
        """
        return EpisodeConfig(course=self.course, gait=self.gait, speed_mps=self.speed, seed=self.seed,
                             duration_s=self.duration_s, noise=self.noise, laser_noise_m=self.laser_noise_m,
                             pushes=self.pushes, body_errors=self.body_errors)

    def record(self) -> dict:
        """The conditions as plain, JSON-ready data, for the manifest.

        Returns
        -------
        dict
            The fields, the terrain kind and friction of the drawn segment, and the course as
            :meth:`robot.sim.course.Course.to_dict` gives it.
        """
        terrain = self.course.segments[1]
        return {
            "episode": self.episode, "seed": self.seed, "gait": self.gait, "duration_s": self.duration_s,
            "terrain": terrain.kind, "friction": terrain.friction, "course": self.course.to_dict(),
            "speed_mps": self.speed.before_mps, "speed_after_mps": self.speed.after_mps,
            "speed_change_at_s": self.speed.at_s,
            "pushes": [{**asdict(p), "force_n": list(p.force_n)} for p in self.pushes],
            "noise": asdict(self.noise), "laser_noise_m": self.laser_noise_m,
            "body_errors": {**asdict(self.body_errors), "torso_com_offset_m": list(self.body_errors.torso_com_offset_m)},
        }


def _generator(config: CampaignConfig, episode: int, part: int) -> np.random.Generator:
    return np.random.default_rng([config.values["seed"], episode, part])


def _uniform(rng: np.random.Generator, pair) -> float:
    low, high = pair
    return float(low) if low == high else float(rng.uniform(low, high))


def _choice(rng: np.random.Generator, weights: dict) -> str:
    names = list(weights)
    p = np.array([weights[n] for n in names])
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def _terrain(values: dict, rng: np.random.Generator, kind: str, friction: float, seed: int):
    """One segment of ``kind``, its parameters drawn from ``course.<kind>.*``."""
    get = {key.rsplit(".", 1)[1]: pair for key, pair in values.items() if key.startswith(f"course.{kind}.")}
    length = _uniform(rng, get["length_m"]) if "length_m" in get else 0.0
    if kind == "flat":
        return Flat(length, friction=friction)
    if kind == "rough":  # the boxes' heights and sides lie between half the drawn figure and it
        height, size = _uniform(rng, get["height_m"]), _uniform(rng, get["size_m"])
        density = _uniform(rng, get["density_per_m2"])
        # foam is drawn only where it may come, so that a config without foam draws what it drew before
        soft = get["soft_probability"] > 0 and bool(rng.random() < get["soft_probability"])
        return RoughGround(length, height_range_m=(height / 2, height), size_range_m=(size / 2, size),
                           density_per_m2=density, width_m=ROUGH_WIDTH_M, seed=seed, friction=friction, soft=soft)
    if kind == "bumps":  # one bump per equal share of the segment, anywhere in its share
        count = int(rng.integers(get["count"][0], get["count"][1] + 1))
        diameter, share = _uniform(rng, get["diameter_m"]), length / max(count, 1)
        positions = [share * (j + rng.uniform(diameter / 2 / share, 1 - diameter / 2 / share)) for j in range(count)]
        return Bumps(length, positions_m=tuple(positions), height_m=_uniform(rng, get["height_m"]),
                     diameter_m=diameter, friction=friction)
    if kind == "steps":  # a platform: up by the rise, along the first tread, down again
        rise = _uniform(rng, get["rise_m"])
        return Steps((rise, -rise), (_uniform(rng, get["tread_m"]), _uniform(rng, get["tread_m"])), friction=friction)
    return Slope(_uniform(rng, get["angle_rad"]), _uniform(rng, get["ramp_m"]), _uniform(rng, get["top_m"]),
                 descend=True, friction=friction)


def episode_conditions(config: CampaignConfig, episode: int) -> Conditions:
    """Episode ``episode``'s conditions: a pure function of the config and the index.

    Parameters
    ----------
    config : CampaignConfig
        The campaign.
    episode : int
        The episode's index, in [0, ``config.episodes``).

    Returns
    -------
    Conditions

    Raises
    ------
    ValueError
        If ``episode`` is out of range.
    InvalidCampaignError
        If the drawn terrain cannot be built.

    Examples
    --------
    >>> config = load_campaign_config("tiny")
    >>> episode_conditions(config, 3) == episode_conditions(config, 3)
    True
    """
    if not (0 <= episode < config.episodes):
        raise ValueError(f"episode: expected an index in [0, {config.episodes}), got {episode!r}")
    v = config.values
    motion = _generator(config, episode, _MOTION)
    gait = _choice(motion, v["gait"])
    rng = _generator(config, episode, _COURSE)
    seed = int(rng.integers(2**31))
    friction = _uniform(rng, v["course.friction"])
    kind = _choice(rng, v["course.terrain"])
    lead_m = max(_uniform(rng, v["course.lead_m"]), start_front_m(gait) + START_CLEARANCE_M)
    try:
        segments = (Flat(lead_m, friction=friction), _terrain(v, rng, kind, friction, seed),
                    Flat(_uniform(rng, v["course.tail_m"]), friction=friction))
    except InvalidTerrainError as error:
        raise InvalidCampaignError(f"episode {episode}: course.{kind}: {error}") from None
    course = Course(f"{v['name']}-{episode}", segments, goal_m=sum(s.length_m for s in segments),
                    description=f"episode {episode} of campaign {v['name']!r}")
    before, after = _uniform(motion, v[f"speed.{gait}_mps"]), _uniform(motion, v[f"speed.{gait}_mps"])
    at_s = _uniform(motion, v["speed.change_at_s"])
    changes = bool(motion.random() < v["speed.change_probability"])
    speed = SpeedChange(before, after, at_s) if changes else SpeedChange(before, before)
    rng = _generator(config, episode, _PUSHES)
    pushes = []
    for _ in range(int(rng.integers(v["pushes.count"][0], v["pushes.count"][1] + 1))):
        force, direction = _uniform(rng, v["pushes.force_n"]), _uniform(rng, v["pushes.direction_rad"])
        pushes.append(Push(v["pushes.body"], (force * math.cos(direction), force * math.sin(direction), 0.0),
                           start_s=_uniform(rng, v["pushes.start_s"]), duration_s=_uniform(rng, v["pushes.duration_s"])))
    rng = _generator(config, episode, _NOISE)
    noise = SensorNoise(*(_uniform(rng, v[f"noise.{name}"]) for name in ("zmp_m", "cog_m", "tilt_rad", "rate_rad_s")))
    laser_noise_m = _uniform(rng, v["noise.laser_m"])
    rng = _generator(config, episode, _MODEL)
    body_errors = BodyErrors(_uniform(rng, v["model.mass_scale"]),
                             (_uniform(rng, v["model.torso_com_x_m"]), _uniform(rng, v["model.torso_com_y_m"]), 0.0),
                             _uniform(rng, v["model.servo_gain_scale"]))
    return Conditions(episode, seed, gait, course, speed, tuple(sorted(pushes, key=lambda p: p.start_s)), noise,
                      laser_noise_m, episode_duration_s(config, gait), body_errors)


def episode_duration_s(config: CampaignConfig, gait: str) -> float:
    """How long [s] an episode of ``gait`` lasts at most: ``duration_s``, or with ``same_distance`` as long as
    it takes that gait to cover, at its mean speed, the ground the fastest gait covers in ``duration_s`` (to
    the millisecond).

    Without it a crawl (0.01-0.05 m/s) ends its 20 s where a biped (0.03-0.12 m/s) is well into its terrain:
    in the default campaign of 2026-12-24, 56 % of the crawl's episodes never reached their terrain segment,
    and the crawl never fell.

    Parameters
    ----------
    config : CampaignConfig
    gait : str
        A gait of the config.

    Returns
    -------
    float

    Examples
    --------
    >>> config = load_campaign_config("tiny").updated({"same_distance": True, "duration_s": 20.0,
    ...     "speed.biped_mps": [0.03, 0.12], "speed.quadruped_mps": [0.01, 0.05]})
    >>> episode_duration_s(config, "biped"), episode_duration_s(config, "quadruped")  # 0.075 and 0.03 m/s
    (20.0, 50.0)
    """
    v = config.values
    if not v["same_distance"]:
        return v["duration_s"]
    mean_mps = {g: sum(v[f"speed.{g}_mps"]) / 2 for g, weight in v["gait"].items() if weight > 0 or g == gait}
    return round(v["duration_s"] * max(mean_mps.values()) / mean_mps[gait], 3)  # to the physics' 1 ms
