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
  and its ratio to ``risk_cycle_us``.

The last line is JSON. Run: ``python benchmarks/decision.py``
"""

import json

import numpy as np
from timing import per_call_s  # benchmarks/ is on the path when a script runs

from falling_risk import paper_model
from robot.locomotion import FallingRiskForecast, LocomotionLayer, LocomotionParameters
from robot.locomotion.forecast import committed_risk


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

    figures = {
        "decision_us": round(per_call_us(lambda: layer.update(risk)), 2),
        "decision_point_us": round(per_call_us(decision_point), 2),
        "risk_cycle_us": round(per_call_us(lambda: forecast(horizon)), 2),
        "committed_risk_cycle_us": round(per_call_us(lambda: committed_risk(forecast(beyond), windows,
                                                                            len(horizon))), 2),
    }
    figures["decision_to_risk_ratio"] = round(figures["decision_us"] / figures["risk_cycle_us"], 2)
    figures["committed_to_risk_ratio"] = round(figures["committed_risk_cycle_us"] / figures["risk_cycle_us"], 2)
    print(f"decision (speed choice + rewards of every gait): {figures['decision_us']} us; "
          f"with the gait selection of a decision point: {figures['decision_point_us']} us")
    print(f"Falling Risk it consumes (2 gaits x 17 steps): {figures['risk_cycle_us']} us; "
          f"committed over 0.6 m (2 gaits x 29 steps, then the windows): {figures['committed_risk_cycle_us']} us")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
