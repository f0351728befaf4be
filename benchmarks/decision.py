"""One locomotion decision next to the Falling Risk evaluation it consumes.

Prints, measured in the same run:

* ``decision_us``: one :meth:`LocomotionLayer.update`, the decision of every
  time step: strategy II's speed choice (three speeds) and strategy I's
  rewards for every gait over the 17-step horizon, input checks included;
* ``decision_point_us``: ``update`` followed by ``select`` (eq. 9, reward
  reset, eq. 16), what a double-support moment costs;
* ``risk_cycle_us``: the Falling Risk it consumes, ``model.risk_batch`` for
  17 horizon steps x 2 gaits;
* ``committed_risk_cycle_us``: what a model of one step's risk costs
  instead (``LocomotionPolicy(commitment_m=0.6)``): the forecast over the
  horizon and the 12 steps beyond it that the crawl's window needs at
  0.05 m a step, then :func:`~robot.locomotion.forecast.committed_risk`;
  and its ratio to ``risk_cycle_us``;
* ``policy_risk_us``: :meth:`LocomotionPolicy.risk` of the closed loop on
  the shipped learned model (``falling_risk.bundled.DEFAULT_MODEL``), for a
  biped at 0.08 m/s that sees the paper's 50 mm platform 0.6 m ahead: the
  horizon's measurements (x5, x6 from the laser scan for each gait, and for
  the gait in use at the two other speeds), the forecast, the committed
  risk and whether a change of gait fits; and its ratio to
  ``risk_cycle_us``;
* ``terrain_ahead_us``: one :func:`~robot.sim.laser.terrain_ahead` on that
  scan at 25 positions 0.08-2.0 m ahead, the part of ``policy_risk_us``
  that reads the scan; and its ratio to ``risk_cycle_us``.

The last line is JSON. Run: ``python benchmarks/decision.py``
"""

import json

import numpy as np
from timing import per_call_s  # benchmarks/ is on the path when a script runs

from falling_risk import load_model, paper_model
from falling_risk.bundled import DEFAULT_MODEL
from robot.episode.closed_loop import locomotion_policy
from robot.episode.policy import DecisionPoint
from robot.locomotion import FallingRiskForecast, LocomotionLayer, LocomotionParameters
from robot.locomotion.forecast import committed_risk
from robot.sim.laser import LaserRangeFinder, sensor_pose, terrain_ahead
from robot.sim.terrain import Flat, Steps, Terrain, build_skeleton


def per_call_us(function, calls=2000, repeats=15):
    """Median time of one call [us], after one warm-up call."""
    function()
    return per_call_s(function, calls, repeats) * 1e6


def main():
    params = LocomotionParameters()
    model = paper_model()
    forecast = FallingRiskForecast(model)
    rng = np.random.default_rng(0)
    horizon = rng.normal(0, 1, (params.horizon_steps + 1, 6)) * model.limits.sigma("biped")
    risk = forecast(horizon)
    windows = [8, 12]  # 0.6 m of ground in biped steps at 0.08 m/s and in crawl steps of 0.05 m
    beyond = rng.normal(0, 1, (len(horizon) + max(windows), 6)) * model.limits.sigma("biped")
    layer = LocomotionLayer(params)

    def decision_point():
        layer.update(risk)
        layer.select()

    policy = locomotion_policy(load_model(DEFAULT_MODEL))
    platform = Terrain.from_segments([Flat(0.6), Steps((0.05, -0.05), (0.3, 0.3)), Flat(3.0)])
    scan = LaserRangeFinder([build_skeleton(platform)]).scan(sensor_pose([0.0, 0.0, 0.95]))
    point = DecisionPoint(0.0, "biped", 0.08, 0.0, np.array([0.02, 0.005, 0.005, 0.08]), scan)
    positions = np.linspace(0.08, 2.0, 25)

    figures = {
        "decision_us": round(per_call_us(lambda: layer.update(risk)), 2),
        "decision_point_us": round(per_call_us(decision_point), 2),
        "risk_cycle_us": round(per_call_us(lambda: forecast(horizon)), 2),
        "committed_risk_cycle_us": round(per_call_us(lambda: committed_risk(forecast(beyond), windows,
                                                                            len(horizon))), 2),
        "policy_risk_us": round(per_call_us(lambda: policy.risk(point), calls=50, repeats=7), 1),
        "terrain_ahead_us": round(per_call_us(lambda: terrain_ahead(scan, positions), calls=300, repeats=7), 1),
    }
    figures["decision_to_risk_ratio"] = round(figures["decision_us"] / figures["risk_cycle_us"], 2)
    figures["committed_to_risk_ratio"] = round(figures["committed_risk_cycle_us"] / figures["risk_cycle_us"], 2)
    figures["policy_risk_to_risk_ratio"] = round(figures["policy_risk_us"] / figures["risk_cycle_us"], 1)
    figures["terrain_ahead_to_risk_ratio"] = round(figures["terrain_ahead_us"] / figures["risk_cycle_us"], 1)
    print(f"decision (speed choice + rewards of every gait): {figures['decision_us']} us; "
          f"with the gait selection of a decision point: {figures['decision_point_us']} us")
    print(f"Falling Risk it consumes (2 gaits x 17 steps): {figures['risk_cycle_us']} us; "
          f"committed over 0.6 m (2 gaits x 29 steps, then the windows): {figures['committed_risk_cycle_us']} us")
    print(f"LocomotionPolicy.risk on the learned model, laser scan to committed risk: {figures['policy_risk_us']} us")
    print(f"terrain_ahead at 25 positions: {figures['terrain_ahead_us']} us")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
