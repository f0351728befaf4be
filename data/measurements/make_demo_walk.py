"""Write demo_walk.csv: a synthetic measurement sequence for the demo.

It is NOT a simulated or recorded episode: it stands in until the DART
simulator of the robot package produces real ones. It is built to exercise
the model in the situations of the paper's experiment (Section VI), at 50 Hz:

==========  =====================================================
time [s]    situation
==========  =====================================================
0 - 5       flat ground, small tracking errors
5 - 10      cushions (~10 mm): larger ZMP, COG and posture errors,
            invisible to the laser
10 - 13     flat ground; 11.0 - 11.2 s the laser drops out (NaN)
13 - 16     the paper's 50 mm steps seen ahead
16 - 20     a 0.08 rad slope seen ahead
==========  =====================================================

Run: ``python data/measurements/make_demo_walk.py`` (seeded, reproducible).
"""

from pathlib import Path

import numpy as np
import pandas as pd

RATE_HZ = 50
SEED = 20240513


def smooth_noise(rng, n, std, tau_s=0.3):
    """First-order low-passed Gaussian noise with standard deviation ``std``."""
    alpha = 1.0 / (tau_s * RATE_HZ)
    white = rng.normal(0.0, std * np.sqrt(2 / alpha), n)
    out = np.empty(n)
    out[0] = rng.normal(0.0, std)
    for k in range(1, n):
        out[k] = (1 - alpha) * out[k - 1] + alpha * white[k]
    return out


def main(out: Path = Path(__file__).with_name("demo_walk.csv")) -> None:
    rng = np.random.default_rng(SEED)
    t = np.arange(0, 20, 1 / RATE_HZ)
    n = len(t)
    rough = ((t >= 5) & (t < 10)).astype(float)
    gain = 1.0 + 1.5 * rough
    x = pd.DataFrame({"time_s": np.round(t, 4)})
    x["x1"] = np.abs(smooth_noise(rng, n, 0.006)) * gain  # ZMP error [m]
    x["x2"] = np.abs(smooth_noise(rng, n, 0.004)) * gain  # COG tracking error [m]
    x["x3"] = np.abs(smooth_noise(rng, n, 0.012)) * gain  # torso posture error [rad]
    x["x4"] = np.abs(smooth_noise(rng, n, 0.04, tau_s=0.1)) * gain  # torso rate [rad/s]
    slope = np.where(t >= 16, 0.08, 0.0)
    step = np.where((t >= 13) & (t < 16), 0.05, 0.0)
    x["x5"] = np.abs(slope + rng.normal(0, 0.004, n))  # slope ahead [rad]
    x["x6"] = np.abs(step + rng.normal(0, 0.002, n))  # step height ahead [m]
    x.loc[(t >= 11.0) & (t < 11.2), "x6"] = np.nan  # laser dropout
    x.to_csv(out, index=False, float_format="%.6g")
    print(f"wrote {out} ({n} rows)")


if __name__ == "__main__":
    main()
