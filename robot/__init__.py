"""The robot side: the locomotion layer (strategies I and II) and, to come, the DART simulation.

``robot.locomotion`` imports without DART.
"""
