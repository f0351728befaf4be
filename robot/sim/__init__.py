"""The DART world the robot lives in: body, terrain, course, world, laser, sensors.

Modules, not re-exported here, so that importing one does not build or
import what it does not need: :mod:`~robot.sim.body_spec` (dimensions and
masses, plain numbers), :mod:`~robot.sim.body` (the skeleton),
:mod:`~robot.sim.terrain` and :mod:`~robot.sim.course` (the ground and named
courses), :mod:`~robot.sim.world` (physics, servos, pushes),
:mod:`~robot.sim.laser` and :mod:`~robot.sim.sensors` (what the robot senses).
All but ``body_spec`` need dartpy. Nothing here imports the gaits, the
episode or the locomotion layer.
"""
