"""How the body moves: walking-pattern planners and the walkers that drive the DART body.

The planners are numpy only and import without DART:
:mod:`~robot.gait.lipm` (the biped's linear-inverted-pendulum plan) and
:mod:`~robot.gait.kinematics` (leg and arm inverse kinematics). The walkers
turn plans into servo targets for a :class:`robot.sim.body.Robot` and read
its sensors, so they need dartpy: :mod:`~robot.gait.biped`,
:mod:`~robot.gait.crawl`, :mod:`~robot.gait.transition` and
:mod:`~robot.gait.switcher`, which holds one of them at a time. Gaits use
:mod:`robot.sim`; they never import an episode or the locomotion layer.
"""
