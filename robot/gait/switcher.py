"""The gait in use, and the way from one gait to another: stop, transition, start.

A :class:`GaitSwitcher` holds one controller at a time: the walker of the
gait in use (:class:`~robot.gait.biped.BipedWalker` or
:class:`~robot.gait.crawl.CrawlWalker`) or a
:class:`~robot.gait.transition.Transition`. Asked for another gait, it lets
the walker stop (its next step is the last, and it stands), runs the
transition from the pose the robot is actually in, and starts the new
gait's walker from the pose the transition ends in. Every controller runs on
its own clock, which starts when it takes over.

The transitions lead into and out of the default :class:`~robot.gait.crawl.CrawlStance`;
the crawl moves in ``crawl_stance`` (by default the splayed stance, which
crosses the paper's 50 mm steps): its first moves take the soles there, and
before it stops for a transition they go back.

Modes: ``"walking"``, ``"stopping"`` (the walker finishes its last step),
``"transition"``. Only a walking robot has decision points.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from robot.gait.biped import BipedWalker
from robot.gait.crawl import SPLAYED_STANCE, CrawlStance, CrawlWalker, stance_positions
from robot.gait.lipm import LipmWalkPlanner
from robot.gait.transition import Transition
from robot.sim.body import SIDES, Robot, build_robot
from robot.sim.sensors import BOTTOM_Z_M

WALKERS = {"biped": BipedWalker, "quadruped": CrawlWalker}
#: The highest speed [m/s] each gait's walker takes (the biped with its default plan).
MAX_SPEED_MPS = {"biped": LipmWalkPlanner().max_speed_mps, "quadruped": CrawlWalker.max_speed_mps}
WALKING, STOPPING, TRANSITION = "walking", "stopping", "transition"
#: The crawl stance a transition ends in or starts from.
TRANSITION_STANCE = CrawlStance()


def check_gait(gait: str, error: type[Exception] = ValueError) -> str:
    """The one check of a gait's name in :mod:`robot`: a key of :data:`WALKERS`, or ``error`` naming the choices.

    Parameters
    ----------
    gait : str
        The gait asked for.
    error : type
        The exception to raise for an unknown gait (a subclass of ValueError
        such as :class:`robot.episode.runner.InvalidEpisodeError`).

    Returns
    -------
    str
        ``gait``, known.

    Raises
    ------
    ValueError
        ``error``, for a gait no walker takes.
    """
    if gait not in WALKERS:
        raise error(f"gait: expected one of {sorted(WALKERS)}, got {gait!r}")
    return gait


@cache
def transition_cog_ahead_m(gait: str) -> float:
    """How far ahead of the soles' middle the COG stands [m] in the pose a change of gait enters ``gait`` in.

    A transition keeps the soles where they are, so a change from gait a to
    gait b moves the COG along the heading by
    ``transition_cog_ahead_m(b) - transition_cog_ahead_m(a)``: forward from
    the biped into the crawl stance, as far back the other way (the body
    model standing in each pose; on the paper's course the COG of the next
    decision point moved 0.23-0.33 m forward and 0.13-0.24 m back).

    Parameters
    ----------
    gait : str
        A key of :data:`WALKERS`.

    Returns
    -------
    float
        The COG's distance ahead of the soles' middle [m].

    Examples
    --------
    >>> round(transition_cog_ahead_m("biped"), 3), round(transition_cog_ahead_m("quadruped"), 3)
    (0.0, 0.245)
    """
    model = build_robot()  # the nominal body model, posed; never the simulated robot
    if check_gait(gait) == "quadruped":
        positions = stance_positions(model, TRANSITION_STANCE)
    else:
        positions = BipedWalker(model).initial_positions()
    model.skeleton.setPositions(positions)
    soles_x_m = np.mean([model.soles[side].getTransform().multiply([0.0, 0.0, BOTTOM_Z_M["sole"]])[0]
                         for side in SIDES])
    return float(model.skeleton.getCOM()[0] - soles_x_m)


class GaitSwitcher:
    """Joint targets from the controller in use, switching gaits on request.

    Parameters
    ----------
    robot : Robot
        The body model the controllers plan with (names, joints and the
        nominal mass, for example a new :func:`robot.sim.body.build_robot`):
        never the simulated robot, whose state the controllers do not read.
    gait : str
        The gait the robot starts in (standing in that gait's start pose).
    transition_s : float
        How long a transition lasts (Table I's T_trans, 12 s).
    crawl_stance : CrawlStance
        The stance the quadruped crawls in.
    """

    def __init__(self, robot: Robot, gait: str, transition_s: float = 12.0, crawl_stance: CrawlStance = SPLAYED_STANCE):
        check_gait(gait)
        self.robot = robot
        self.transition_s = transition_s
        self.crawl_stance = crawl_stance
        self.gait = gait
        self.mode = WALKING
        self.controller = CrawlWalker(robot, stance=crawl_stance) if gait == "quadruped" else BipedWalker(robot)
        self._start_s = 0.0
        self._next_gait: str | None = None
        self.transitions: list[tuple[float, float, str]] = []  #: (start [s], end [s], to gait)

    def initial_positions(self, ground_z_m: float = 0.0):
        """The robot's generalised positions as the first walker starts.

        Parameters
        ----------
        ground_z_m : float
            The height of the ground the robot stands on [m].

        Returns
        -------
        numpy.ndarray
            One position per degree of freedom of the skeleton (the pelvis free joint included) [rad, m].
        """
        return self.controller.initial_positions(ground_z_m)

    @property
    def speed_mps(self) -> float:
        """The speed of the walker's next step; 0 while stopping or in a transition."""
        return self.controller.speed_mps if self.mode == WALKING else 0.0

    @property
    def step_length_m(self) -> float:
        """How far the next step takes the robot [m] (0 while stopping or in a transition)."""
        return self.controller.step_length_m(self.speed_mps) if self.mode == WALKING else 0.0

    def command(self, gait: str, speed_mps: float) -> None:
        """At a decision point: walk on in ``gait`` at ``speed_mps``, or stop to change to it.

        Parameters
        ----------
        gait : str
            The gait to walk in, a key of :data:`WALKERS`; another than the one in use starts a change of gait.
        speed_mps : float
            The speed of the next step [m/s], capped at the walker's highest; ignored when the gait changes
            (the walker stops instead).

        Raises
        ------
        RuntimeError
            If the robot is not walking (it is stopping or in a transition).
        ValueError
            If the gait is unknown.
        """
        if self.mode != WALKING:
            raise RuntimeError(f"command: the robot is {self.mode}; only a walking robot takes commands")
        check_gait(gait)
        if gait == self.gait:
            self.controller.set_speed(min(speed_mps, self.controller.max_speed_mps))
            return
        if self.gait == "quadruped":
            self.controller.change_stance(TRANSITION_STANCE)
        self.controller.set_speed(0.0)
        self.mode, self._next_gait = STOPPING, gait

    def targets(self, time_s: float, sensed):
        """(joint targets [rad], joint rates [rad/s], reference) of the controller in use.

        Ends a finished transition (the new gait's walker takes over) and starts one once a stopping walker
        stands, so call it every controller period.

        Parameters
        ----------
        time_s : float
            The simulation time [s]; each controller gets it from the time it took over.
        sensed : robot.estimation.state.StateEstimator
            What the robot senses, for the controller in use and for the takeovers (where the robot stands).

        Returns
        -------
        tuple
            (joint targets [rad], joint rates [rad/s], the controller's reference of now).
        """
        if self.mode == TRANSITION and self.controller.done(time_s - self._start_s):
            self.transitions.append((self._start_s, time_s, self._next_gait))
            self.gait, self._next_gait = self._next_gait, None
            self.controller = (CrawlWalker.from_robot(self.robot, sensed, start_stance=TRANSITION_STANCE,
                                                      stance=self.crawl_stance)
                               if self.gait == "quadruped" else BipedWalker.from_robot(self.robot, sensed))
            self.mode, self._start_s = WALKING, time_s
        result = self.controller.targets(time_s - self._start_s, sensed)
        if self.mode == STOPPING and result[2].phase == "standing":
            self.controller = Transition(self.robot, sensed.positions(), to=self._next_gait,
                                         duration_s=self.transition_s)
            self.mode, self._start_s = TRANSITION, time_s
        return result
