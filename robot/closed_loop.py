"""The paper's experiment end to end: a course driven by the locomotion layer, and its Fig. 10.

At every decision point the robot reads Falling Risk for every gait over
the horizon (its current errors and the laser scan ahead), picks the gait
(strategy I) and adjusts the speed (strategy II); see
:class:`robot.policy.LocomotionPolicy`. For comparison it can run strategy I
alone, strategy II alone, or a fixed gait at a fixed speed (``--strategy``).

Run ``python -m robot.closed_loop --course paper_experiment --out out/paper_course``:
it writes the per-period log and the decisions (parquet), a figure in the
style of the paper's Fig. 10 (PNG), and prints the travel time and the
number of falls.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from falling_risk import FallingRiskModel
from falling_risk.bundled import HANDSET_MODEL
from robot.episode import Episode, EpisodeConfig, run_episode, save_panels
from robot.gait.switcher import WALKERS
from robot.locomotion.forecast import FallingRiskForecast
from robot.locomotion.parameters import LocomotionParameters
from robot.policy import LocomotionPolicy

#: The course runs' default model: the hand-set one. With Table I's D = 1/2, the learned default model's
#: calibrated risk crosses D less than a second before a fall on the cushions (docs/closed_loop.md).
COURSE_MODEL = HANDSET_MODEL

#: --strategy -> (gait selection, speed adjustment); "fixed" runs neither.
STRATEGIES = {"both": (True, True), "selection": (True, False), "speed": (False, True), "fixed": (False, False)}


def locomotion_policy(model: FallingRiskModel, strategy: str = "both", params: LocomotionParameters | None = None,
                      initial_gait: str = "biped") -> LocomotionPolicy:
    """The closed loop on ``model``, with the strategies named by ``strategy`` (a key of STRATEGIES)."""
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy: expected one of {sorted(STRATEGIES)}, got {strategy!r}")
    selection, speed = STRATEGIES[strategy]
    lengths = {gait: WALKERS[gait].step_length_m for gait in model.gaits}
    return LocomotionPolicy(FallingRiskForecast(model), lengths, params, initial_gait, selection, speed)


def run_course(course: str = "paper_experiment", model: FallingRiskModel | None = None, strategy: str = "both",
               params: LocomotionParameters | None = None, seed: int = 0, duration_s: float = 400.0) -> Episode:
    """One closed-loop run of ``course``; by default with the hand-set model and Table I's parameters."""
    model = model or FallingRiskModel.load(COURSE_MODEL)
    params = params or LocomotionParameters()
    policy = locomotion_policy(model, strategy, params)
    config = EpisodeConfig(course=course, gait="biped", speed_mps=params.initial_speed_mps["biped"], seed=seed,
                           duration_s=duration_s, transition_s=params.transition_time_s)
    return run_episode(config, policy)


def plot_fig10(episode: Episode, model: FallingRiskModel, path) -> None:
    """Pr(Y = 1), S(a) and R(a) at each selection, and v_n, v_b against time; transitions shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    decisions, log = episode.decisions, episode.log
    t = decisions["time_s"].to_numpy()
    x = decisions[[f"decision_x{i}" for i in range(1, 7)]].to_numpy()
    gait = np.array([model.gaits.index(g) for g in decisions["gait"]])
    finite = np.isfinite(x).all(axis=1)
    factors = np.full((len(t), len(model.structure.factors)), np.nan)
    if finite.any():
        factors[finite] = model.factor_probabilities(x[finite])[np.arange(finite.sum()), gait[finite]]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for i, name in enumerate(model.structure.factors):
        axes[0].plot(t, factors[:, i], ".-", label=f"Pr({name} = 1)")
    axes[0].set_ylabel("Pr(Y = 1)")
    for g in model.gaits:
        axes[1].plot(t, decisions[f"risk_{g}"], ".-", label=f"S({g})")
        axes[2].plot(t, decisions[f"reward_{g}"], ".-", label=f"R({g})")
    axes[1].set_ylabel("Falling Risk S")
    axes[2].set_ylabel("reward R")
    axes[3].step(log["time_s"], log["speed_cmd_mps"], where="post", label="v_n (command)")
    for g in model.gaits:
        axes[3].step(t, decisions[f"basis_speed_{g}_mps"], ":", where="post", label=f"v_b ({g})")
    axes[3].set_ylabel("speed [m/s]")
    axes[3].set_xlabel("time [s]")
    s = episode.summary
    axes[0].set_title(f"{s['course']}: {s['outcome']} at {s['time_s']:.1f} s, {s['transitions']} transitions")
    save_panels(fig, axes, path, episode.transitions)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--course", default="paper_experiment", help="bundled course name or TOML path")
    parser.add_argument("--model", default=str(COURSE_MODEL), help="Falling Risk model (path without suffix)")
    parser.add_argument("--params", help="locomotion parameters (TOML, keys of LocomotionParameters); "
                                         "default: Table I")
    parser.add_argument("--strategy", default="both", choices=sorted(STRATEGIES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=400.0, help="[s]")
    parser.add_argument("--out", default="out/paper_course")
    args = parser.parse_args(argv)
    model = FallingRiskModel.load(args.model)
    params = LocomotionParameters.from_toml(args.params) if args.params else None
    episode = run_course(args.course, model, args.strategy, params, seed=args.seed, duration_s=args.duration)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episode.log.to_parquet(out / "log.parquet", index=False)
    episode.decisions.to_parquet(out / "decisions.parquet", index=False)
    plot_fig10(episode, model, out / "fig10.png")
    falls = int(episode.summary["outcome"] == "fall")
    print(json.dumps(episode.summary))
    print(f"travel time {episode.summary['time_s']:.1f} s, outcome {episode.summary['outcome']}, falls {falls}, "
          f"transitions {episode.summary['transitions']}; wrote {out}/log.parquet, decisions.parquet, fig10.png")


if __name__ == "__main__":
    main()
