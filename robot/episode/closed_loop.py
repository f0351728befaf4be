"""The paper's experiment end to end: a course driven by the locomotion layer.

At every decision point the robot reads Falling Risk for every gait over
the horizon (its current errors and the laser scan ahead), picks the gait
(strategy I) and adjusts the speed (strategy II); see
:class:`robot.episode.policy.LocomotionPolicy`. For comparison it can run strategy I
alone, strategy II alone, or a fixed gait at a fixed speed (``--strategy``).

``falling-risk course --course paper_experiment --out out/paper_course``
writes the per-period log and the decisions (parquet), a figure in the
style of the paper's Fig. 10 (PNG), and prints the travel time and the
number of falls (the figure: :func:`robot.episode.plots.plot_fig10`).
"""

from __future__ import annotations

from falling_risk import FallingRiskModel, load_model
from falling_risk.bundled import DEFAULT_MODEL
from falling_risk.model import STEP
from robot.episode.policy import LocomotionPolicy
from robot.episode.runner import Episode, EpisodeConfig, run_episode
from robot.gait.switcher import WALKERS, check_gait, transition_cog_ahead_m
from robot.gait.transition import TRANSITION_GROUND_M
from robot.locomotion.forecast import FallingRiskForecast
from robot.locomotion.parameters import LocomotionParameters

#: The course runs' default model: the bundled learned one, a risk of one step with its own stability demand.
#: On the paper's course it fell in 1 of 10 seeds where the hand-set model fell in 7 (docs/closed_loop.md).
COURSE_MODEL = DEFAULT_MODEL

#: --strategy -> (gait selection, speed adjustment); "fixed" runs neither.
STRATEGIES = {"both": (True, True), "selection": (True, False), "speed": (False, True), "fixed": (False, False)}


def course_parameters(model: FallingRiskModel, params: LocomotionParameters | None = None) -> LocomotionParameters:
    """The locomotion parameters of a closed loop on ``model``: ``params`` if given, else Table I with its D.

    Parameters
    ----------
    model : FallingRiskModel
        Its ``stability_demand`` (None: Table I's 1/2) replaces Table I's when ``params`` is None.
    params : LocomotionParameters, optional
        Used as they are.

    Returns
    -------
    LocomotionParameters
    """
    if params is not None:
        return params
    if model.stability_demand is None:
        return LocomotionParameters()
    return LocomotionParameters(stability_demand=model.stability_demand)


def locomotion_policy(model: FallingRiskModel, strategy: str = "both", params: LocomotionParameters | None = None,
                      initial_gait: str = "biped", risk_quantile: float | None = None) -> LocomotionPolicy:
    """The closed loop on ``model``: the locomotion layer deciding on its Falling Risk at every decision point.

    A model of the risk of one step (``fall_horizon="step"``) is read as its committed risk over
    :data:`~robot.gait.transition.TRANSITION_GROUND_M`, and a change of gait is offered only where that
    ground reads level (:meth:`~robot.episode.policy.LocomotionPolicy.change_fits`); a model's typical
    readings give the x1..x4 of a gait not in use, and its stability demand replaces Table I's D
    (:func:`course_parameters`). A gait not in use is forecast from where a change into it would leave the
    COG (:func:`~robot.gait.switcher.transition_cog_ahead_m`).

    Parameters
    ----------
    model : FallingRiskModel
        Its gaits must be walkers' (:data:`robot.gait.switcher.WALKERS`).
    strategy : str
        A key of :data:`STRATEGIES`: which of gait selection and speed adjustment run.
    params : LocomotionParameters, optional
        Table I with the model's stability demand by default (:func:`course_parameters`).
    initial_gait : str
        The gait the robot starts in.
    risk_quantile : float, optional
        Decide on this posterior quantile of S instead of S (:class:`~robot.locomotion.forecast.FallingRiskForecast`).

    Returns
    -------
    LocomotionPolicy

    Raises
    ------
    ValueError
        An unknown strategy, or a gait of the model that no walker takes.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy: expected one of {sorted(STRATEGIES)}, got {strategy!r}")
    selection, speed = STRATEGIES[strategy]
    lengths = {gait: WALKERS[check_gait(gait)].step_length_m for gait in model.gaits}
    params = course_parameters(model, params)
    commitment_m = TRANSITION_GROUND_M if model.fall_horizon == STEP else None
    typical = model.typical_readings
    typical_errors = None if typical is None else {gait: typical[gait][:4] for gait in model.gaits}
    transition_cog_m = {gait: transition_cog_ahead_m(gait) for gait in model.gaits}
    forecast = FallingRiskForecast(model, risk_quantile=risk_quantile)
    return LocomotionPolicy(forecast, lengths, params, initial_gait, selection, speed, commitment_m, typical_errors,
                            transition_cog_m)


def run_course(course: str = "paper_experiment", model: FallingRiskModel | None = None, strategy: str = "both",
               params: LocomotionParameters | None = None, seed: int = 0, duration_s: float = 400.0,
               progress: bool = False, record_poses: bool = False, risk_quantile: float | None = None) -> Episode:
    """One closed-loop run of ``course``.

    Parameters
    ----------
    course : str or Course
        A bundled course's name, a course TOML path, or a :class:`~robot.sim.course.Course`.
    model : FallingRiskModel, optional
        The Falling Risk the layer decides on; the bundled learned model (``COURSE_MODEL``) by default.
    strategy : str
        A key of :data:`STRATEGIES`.
    params : LocomotionParameters, optional
        Table I with the model's stability demand by default (:func:`course_parameters`).
    seed : int
        Of the sensor noise and of rough ground.
    duration_s : float
        The longest simulated time [s].
    progress : bool
        A bar over simulated time, on a terminal.
    record_poses : bool
        Keep every body's pose at every control period, to render the run (``Episode.poses``).
    risk_quantile : float, optional
        Decide on this posterior quantile of S instead of S (:func:`locomotion_policy`).

    Returns
    -------
    Episode
    """
    model = model or load_model(COURSE_MODEL)
    params = course_parameters(model, params)
    policy = locomotion_policy(model, strategy, params, risk_quantile=risk_quantile)
    return run_episode(course_config(course, params, seed, duration_s, record_poses), policy, progress=progress)


def course_config(course="paper_experiment", params: LocomotionParameters | None = None, seed: int = 0,
                  duration_s: float = 400.0, record_poses: bool = False) -> EpisodeConfig:
    """The episode of a course run (:func:`run_course`): the biped at Table I's v_b0, the transition's T_trans.

    Parameters
    ----------
    course, params, seed, duration_s, record_poses
        As for :func:`run_course`.

    Returns
    -------
    EpisodeConfig
    """
    params = params or LocomotionParameters()
    return EpisodeConfig(course=course, gait="biped", speed_mps=params.initial_speed_mps["biped"], seed=seed,
                         duration_s=duration_s, transition_s=params.transition_time_s, record_poses=record_poses)
