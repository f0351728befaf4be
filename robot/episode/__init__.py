"""One run of the simulated robot: observe, decide, log, check for the end.

:func:`run_episode` (:mod:`~robot.episode.runner`) steps a :mod:`robot.sim`
world with a walker of :mod:`robot.gait`. Its steps have a module each:
*observe* (:mod:`~robot.episode.observe`: the sensors, the measurement
vector x1..x6 of :mod:`~robot.episode.measurements`, what the policy sees),
*decide* (:mod:`~robot.episode.decide`: a policy of
:mod:`~robot.episode.policy` sets gait and speed at decision points), *log*
(the robot's state with the simulator's ground truth,
:mod:`~robot.episode.ground_truth`, for labels and checks only) and the
*end check* (the goal, or a fall or a divergence read off the physics,
:mod:`~robot.episode.falls`). :func:`run_course` is the paper's closed loop
on a course (:mod:`~robot.episode.closed_loop`); :mod:`~robot.episode.plots`
draws an episode and the paper's Fig. 10.
"""

from robot.episode.closed_loop import run_course
from robot.episode.runner import Episode, EpisodeConfig, run_episode

__all__ = ["Episode", "EpisodeConfig", "run_course", "run_episode"]
