"""Figures of an episode: its log against time, the paper's Fig. 10 of a closed-loop run, and S with its band.

matplotlib (Agg backend) is imported only when a figure is drawn, so that
running episodes needs no plotting stack.
"""

from __future__ import annotations

import numpy as np

from falling_risk import FallingRiskModel
from robot.episode.measurements import MEASUREMENTS
from robot.episode.runner import Episode


def _pyplot():
    """matplotlib's pyplot on the Agg backend (no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_episode(episode: Episode, path) -> None:
    """COG and ZMP, speed, and x1..x6 against time, to a PNG.

    Parameters
    ----------
    episode : Episode
    path : str or path-like
        The PNG to write.
    """
    plt = _pyplot()
    log = episode.log
    t = log["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(t, log["cog_x_m"], label="COG x")
    axes[0].plot(t, log["cog_ref_x_m"], "--", label="COG x, plan")
    axes[0].plot(t, log["zmp_ref_x_m"], ":", label="ZMP x, plan")
    axes[0].set_ylabel("x [m]")
    axes[1].plot(t, log["cog_y_m"], label="COG y")
    axes[1].plot(t, log["cog_ref_y_m"], "--", label="COG y, plan")
    axes[1].plot(t, log["zmp_ref_y_m"], ":", label="ZMP y, plan")
    axes[1].set_ylabel("y [m]")
    axes[2].plot(t, log["speed_cmd_mps"], label="speed command")
    axes[2].set_ylabel("speed [m/s]")
    for name in MEASUREMENTS:
        axes[3].plot(t, log[name], lw=0.8, label=name)
    axes[3].set_ylabel("x1..x6 [SI]")
    axes[3].set_yscale("symlog", linthresh=0.01)
    axes[3].set_xlabel("time [s]")
    s = episode.summary
    axes[0].set_title(f"{s['course']}, {s['gait']}, seed {s['seed']}: {s['outcome']} at {s['time_s']} s "
                      f"{s['event_reason']}".strip())
    save_panels(fig, axes, path, episode.transitions)


def plot_fig10(episode: Episode, model: FallingRiskModel, path) -> None:
    """Pr(Y = 1), S(a) and R(a) at each selection, and v_n, v_b against time; transitions shaded.

    Parameters
    ----------
    episode : Episode
        A closed-loop run (:func:`robot.episode.closed_loop.run_course`): its decisions carry the model's
        readings (x1..x6, and x7 for a model that reads the speed), risks, rewards and basis speeds.
    model : FallingRiskModel
        The model it decided on, for the factors' probabilities.
    path : str or path-like
        The PNG to write.
    """
    plt = _pyplot()
    decisions, log = episode.decisions, episode.log
    t = decisions["time_s"].to_numpy()
    x = decisions[[f"decision_{column}" for column in model.limits.columns]].to_numpy()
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


def plot_risk_band(episode: Episode, model: FallingRiskModel, path, level: float = 0.9) -> None:
    """S(a) with its credible band at each decision's readings, against time; transitions shaded.

    One panel per gait, on a log scale: S(a) (the posterior mean) and the central ``level`` interval of
    :meth:`falling_risk.FallingRiskModel.risk_interval_batch`, at the readings the layer decided on (those of
    the gait in use, read by every gait's tables). Decisions with a missing reading are left out. The axis
    reaches down to a thousandth of the lowest S: a column that never saw a fall has a lower end that is
    practically 0 (the shipped crawl's reaches 1e-24).

    Parameters
    ----------
    episode : Episode
        A closed-loop run whose decisions carry the model's readings.
    model : FallingRiskModel
        The model it decided on; it must have CPT counts.
    path : str or path-like
        The PNG to write.
    level : float
        The band's posterior probability.

    Raises
    ------
    falling_risk.InvalidModelError
        If the model has no CPT counts.
    """
    plt = _pyplot()
    decisions = episode.decisions
    x = decisions[[f"decision_{column}" for column in model.limits.columns]].to_numpy()
    finite = np.isfinite(x).all(axis=1)
    t = decisions["time_s"].to_numpy()[finite]
    interval = model.risk_interval_batch(x[finite], level)
    fig, axes = plt.subplots(len(model.gaits), 1, figsize=(9, 3 * len(model.gaits)), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for i, (ax, gait) in enumerate(zip(axes, model.gaits)):
        ax.fill_between(t, interval.low[:, i], interval.high[:, i], step="post", alpha=0.3,
                        label=f"{level:.0%} credible interval")
        ax.step(t, interval.mean[:, i], where="post", label=f"S({gait})")
        ax.set_yscale("log")
        ax.set_ylim(bottom=max(interval.mean[:, i].min(), 1e-300) / 1000.0)
        ax.set_ylabel(f"S({gait})")
    axes[-1].set_xlabel("time [s]")
    s = episode.summary
    axes[0].set_title(f"{s['course']}: {s['outcome']} at {s['time_s']:.1f} s; S at the readings decided on")
    save_panels(fig, axes, path, episode.transitions)


def save_panels(fig, axes, path, transitions=()) -> None:
    """Legends, grids and the transitions shaded on every panel; write the PNG and close the figure.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    axes : sequence of matplotlib.axes.Axes
    path : str or path-like
    transitions : sequence
        (start [s], end [s], to gait) of each transition.
    """
    plt = _pyplot()
    for ax in axes:
        for start_s, end_s, _ in transitions:
            ax.axvspan(start_s, end_s, color="0.85", zorder=0)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
