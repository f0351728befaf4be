"""The robot: a DART simulation of a multi-locomotion robot, its gaits, episodes, and the locomotion layer.

Four subpackages, each with one job (``docs/architecture.md`` draws them):

``robot.locomotion``
    Strategies I and II of the paper (eq. 6-16): Falling Risk in, gait and
    speed out. numpy only: it never imports DART or another subpackage.
``robot.sim``
    The DART world: the body, terrain, courses, the world with its servos
    and pushes, the laser range finder and the other sensors. Everything here
    needs dartpy but :mod:`robot.sim.body_spec` (plain dimensions).
``robot.gait``
    How the body moves: the planners (:mod:`~robot.gait.lipm`,
    :mod:`~robot.gait.kinematics`, numpy only) and the walkers that turn them
    into servo targets (biped, crawl, transitions, the gait switcher).
``robot.episode``
    One run of the robot: the runner (observe, decide, log, end check), the
    policies that decide at decision points, the measurement vector x1..x6,
    ground truth, falls, and the paper's closed loop.

Imports point one way: ``episode`` uses ``gait``, ``sim`` and
``locomotion``; ``gait`` uses ``sim``; ``sim`` and ``locomotion`` use no
other subpackage. Any of them may use :mod:`falling_risk`; none uses
:mod:`learning`.
"""
