"""The locomotion layer: Falling Risk in, gait and speed out (paper eq. 6-16).

Independent of DART: it sees Falling Risk only as an array of shape
(n_gaits, N + 1).
"""

from robot.locomotion.forecast import FallingRiskForecast, RiskForecast
from robot.locomotion.layer import LocomotionLayer, Selection
from robot.locomotion.parameters import InvalidParameterError, LocomotionParameters
from robot.locomotion.selection import RewardSelector, greedy_choice
from robot.locomotion.speed import SpeedAdjuster

__all__ = [
    "FallingRiskForecast",
    "InvalidParameterError",
    "LocomotionLayer",
    "LocomotionParameters",
    "RewardSelector",
    "RiskForecast",
    "Selection",
    "SpeedAdjuster",
    "greedy_choice",
]
