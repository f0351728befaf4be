"""The paper's analysis of strategy II (Section V-C, Fig. 5): dR/dv over S and dv.

With gamma_R = 0 and N = 0, as the paper sets them, the reward of the gait in
use at speed v = v_b + dv is

    R(v) = C_R v (1 - sigma),  sigma = expit(r (S + C_v dv / v_b - D)),

so  dR/dv = C_R (1 - sigma) - C_R v r (C_v / v_b) sigma (1 - sigma).

The three regions of Fig. 5, as this module classifies a Falling Risk S over
the whole speed range dv in [v_b0 / 2, 3 v_b0 / 2] - v_b0:

* (i) stable: dR/dv > 0 for every dv, so the speed rises;
* (ii) uncertain: dR/dv < 0 somewhere, at high dv first, so the speed falls;
* (iii) unstable: a speed step changes R by no more than the reward resolution
  for every dv, so the speed holds and gait selection takes over.

``falling-risk fig5`` draws the figure.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.special import expit

from robot.locomotion.parameters import LocomotionParameters


def reward_speed_gradient(risk, dv_mps, basis_speed_mps: float, params: LocomotionParameters) -> np.ndarray:
    """dR/dv [reward per m/s] at Falling Risk ``risk`` and speed offset ``dv_mps`` (broadcast)."""
    risk, dv = np.asarray(risk, dtype=float), np.asarray(dv_mps, dtype=float)
    c_v = basis_speed_mps if params.speed_influence_mps is None else params.speed_influence_mps
    r = params.penalty_steepness
    sigma = expit(r * (risk + c_v * dv / basis_speed_mps - params.stability_demand))
    speed = basis_speed_mps + dv
    return params.reward_coefficient * ((1 - sigma) - speed * r * (c_v / basis_speed_mps) * sigma * (1 - sigma))


def paper_analysis_parameters(params: LocomotionParameters | None = None) -> LocomotionParameters:
    """``params`` with gamma_R = 0 and N = 0, the simplification of Section V-C."""
    return replace(params or LocomotionParameters(), past_discount=0.0, horizon_steps=0)


@dataclass(frozen=True)
class SpeedRegions:
    """Where the regions of Fig. 5 lie on the Falling Risk axis, for one gait."""

    risk: np.ndarray  #: the Falling Risk grid
    dv_mps: np.ndarray  #: the speed-offset grid
    gradient: np.ndarray  #: dR/dv, shape (len(dv_mps), len(risk))
    region: np.ndarray  #: 1, 2 or 3 per risk value

    def bounds(self, region: int) -> tuple[float, float]:
        """The smallest and largest S of a region (NaN when it is empty)."""
        s = self.risk[self.region == region]
        return (float(s.min()), float(s.max())) if s.size else (np.nan, np.nan)


def speed_regions(gait: str = "biped", params: LocomotionParameters | None = None, n_grid: int = 401) -> SpeedRegions:
    """dR/dv on a grid of S in [0, 1] and dv over the speed range, with its regions."""
    params = paper_analysis_parameters(params)
    basis = params.initial_speed_mps[gait]
    low, high = params.speed_limits_mps(gait)
    risk = np.linspace(0.0, 1.0, n_grid)
    dv = np.linspace(low - basis, high - basis, n_grid)
    gradient = reward_speed_gradient(risk[None, :], dv[:, None], basis, params)
    holds = (np.abs(gradient) * params.speed_step_mps(gait) <= params.reward_resolution).all(axis=0)
    rises = (gradient > 0).all(axis=0)
    region = np.where(holds, 3, np.where(rises, 1, 2))
    return SpeedRegions(risk, dv, gradient, region)


def plot_speed_regions(regions: SpeedRegions, gait: str, path) -> None:
    """Fig. 5: dR/dv over (S, dv) with the three regions marked, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import SymLogNorm

    fig, ax = plt.subplots(figsize=(8, 4.5))
    limit = np.abs(regions.gradient).max()
    image = ax.pcolormesh(regions.risk, regions.dv_mps * 1000, regions.gradient, cmap="RdBu", shading="auto",
                          norm=SymLogNorm(linthresh=1.0, vmin=-limit, vmax=limit))
    ax.contour(regions.risk, regions.dv_mps * 1000, regions.gradient, levels=[0.0], colors="k", linewidths=1)
    fig.colorbar(image, ax=ax, label="dR/dv [reward per m/s]")
    for number, name in ((1, "(i) stable"), (2, "(ii) uncertain"), (3, "(iii) unstable")):
        low, high = regions.bounds(number)
        if np.isnan(low):
            continue
        if number < 3:
            ax.axvline(high, color="k", ls="--", lw=0.8)
        ax.text((low + high) / 2, regions.dv_mps.max() * 1000 * 0.85, name, ha="center", fontsize=10,
                bbox={"facecolor": "white", "alpha": 0.7, "lw": 0})
    ax.set_xlabel("Falling Risk S")
    ax.set_ylabel("speed difference dv [mm/s]")
    ax.set_title(f"Strategy II, {gait}: dR/dv with gamma_R = 0, N = 0 (paper Fig. 5); black: dR/dv = 0")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
