"""State estimation: what the robot knows of itself, from its sensor readings and its nominal body model only.

Robot software, not simulator: nothing here reads the simulated robot.
:mod:`~robot.estimation.attitude` turns the IMU's gyro and accelerometer into
the torso's attitude and a gyro-bias estimate (a complementary filter on
SO(3)); :mod:`~robot.estimation.state` poses the nominal body model in the
encoder readings and that attitude, and gives the limb loads from the
force/torque readings, the limb ends' and the COG's positions, the ZMP's
ingredients and a leg odometry. The walkers and the measurement vector read
only a :class:`~robot.estimation.state.StateEstimator`.
"""
