"""Decide: at every decision point of the gait in use, the policy sets the gait and the speed.

A decision point is the start of a double support (of all four limbs down,
for the crawl). The :class:`Decider` waits there until the robot walks (not
stopping, not in a transition) and the policy has something to decide on
(:meth:`robot.episode.observe.PolicyView.ready`), asks the policy, commands
the walker and keeps one row per decision for the episode's ``decisions``.
"""

from __future__ import annotations

from robot.episode.observe import PolicyView
from robot.gait.switcher import WALKING, GaitSwitcher


class Decider:
    """The policy at the walker's decision points, and the decisions it took.

    Parameters
    ----------
    policy
        Has ``decide(DecisionPoint) -> Decision`` (:mod:`robot.episode.policy`).
    view : PolicyView
        What the policy decides on, kept by the observe step.
    """

    def __init__(self, policy, view: PolicyView):
        self.policy = policy
        self.view = view
        self.rows: list[dict] = []  #: one per decision: time, gait, next gait, speed, what it was decided on
        self._due = True  # a decision point has come and not been decided at yet
        self._was_double_support = False

    def at(self, time_s: float, reference, motion: GaitSwitcher, cog_x_m: float) -> None:
        """After the walker's targets of ``time_s`` [s]: decide if a decision point is due and can be decided.

        Parameters
        ----------
        time_s : float
        reference : WalkReference or CrawlReference
            What the walker plans now (its double support starts decision points).
        motion : GaitSwitcher
            Takes the decision.
        cog_x_m : float
            The robot's estimated COG x [m] (odometry frame), which the decision point carries.
        """
        self._due |= reference.is_double_support and not self._was_double_support
        self._was_double_support = reference.is_double_support
        if not (self._due and motion.mode == WALKING and self.view.ready()):
            return
        point = self.view.point(time_s, motion.gait, motion.speed_mps, cog_x_m)
        decision = self.policy.decide(point)
        motion.command(decision.gait, decision.speed_mps)
        self.rows.append({"time_s": time_s, "cog_x_m": point.cog_x_m, "gait": point.gait, "next_gait": decision.gait,
                          "speed_cmd_mps": decision.speed_mps, **decision.details})
        self.view.clear()
        self._due = False
