"""The demo: Falling Risk over a measurement sequence, as a plot and a text summary.

Loads a saved model and a CSV of measurements (``time_s`` and one column per
measured node, ``x1`` .. ``x6``, and optionally ``gait``, the gait walked),
evaluates S(a) for every gait, treats NaN readings as sensor dropouts (worst
case, see :meth:`FallingRiskModel.risk_batch`), and writes a plot and a text
summary. Where the CSV names the gait walked and the model has typical
readings, a gait not walked is read as the locomotion layer reads it: on its
typical errors x1..x4 and the row's terrain ahead x5, x6 (and, for a model
that reads more, such as the speed x7, on its typical readings of those).

Run ``falling-risk demo --help``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from falling_risk.bundled import DEFAULT_MODEL, DEMO_MEASUREMENTS
from falling_risk.errors import InvalidMeasurementError
from falling_risk.limits import ERROR_READINGS, PAPER_MEASUREMENTS, errors_in_other_gait
from falling_risk.model import STEP, FallingRiskModel
from falling_risk.persistence import load_model


def load_measurements(path, columns) -> tuple[np.ndarray, np.ndarray]:
    """Read a CSV of readings, checked: its columns, its time, a complete last row.

    Parameters
    ----------
    path : path
        A CSV with a header: ``time_s`` and the reading ``columns`` (other
        columns are ignored); an empty field is a missing reading (NaN).
    columns : sequence of str
        The readings' columns, in measurement-vector order: a model's
        ``limits.columns`` (``x1`` .. ``x6``).

    Returns
    -------
    time_s : ndarray of shape (n_rows,)
        Strictly increasing sample times [s].
    x : ndarray of shape (n_rows, len(columns))
        The readings, NaN where missing.

    Raises
    ------
    InvalidMeasurementError
        For a file that ends mid-row, is not CSV, lacks a column, holds a
        value that is not a number, or whose time does not increase.
    """
    path = Path(path)
    raw = path.read_bytes()
    if raw and not raw.endswith(b"\n"):
        raise InvalidMeasurementError(f"{path}: the file ends mid-row (half-written?)")
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise InvalidMeasurementError(f"{path}: not a readable CSV ({' '.join(str(error).split())})") from None
    columns = ["time_s", *columns]
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise InvalidMeasurementError(f"{path}: missing columns {missing}")
    for column in columns:
        if not pd.api.types.is_numeric_dtype(table[column]):
            bad = table[column][pd.to_numeric(table[column], errors="coerce").isna() & table[column].notna()]
            raise InvalidMeasurementError(f"{path}: column {column!r} row {bad.index[0]}: {bad.iloc[0]!r} is not a number")
    time_s = table["time_s"].to_numpy(dtype=float)
    if len(time_s) == 0 or not np.isfinite(time_s).all() or (np.diff(time_s) <= 0).any():
        raise InvalidMeasurementError(f"{path}: 'time_s' must be finite and strictly increasing")
    return time_s, table[columns[1:]].to_numpy(dtype=float)


def load_gaits(path, gaits) -> np.ndarray | None:
    """The gait walked in each row of a CSV of readings, or None if it has no ``gait`` column.

    Parameters
    ----------
    path : path
        A CSV of readings that :func:`load_measurements` accepts.
    gaits : sequence of str
        The model's gaits.

    Returns
    -------
    ndarray of str, shape (n_rows,), or None

    Raises
    ------
    InvalidMeasurementError
        For a row whose gait is not one of ``gaits``.
    """
    table = pd.read_csv(path)
    if "gait" not in table.columns:
        return None
    walked = table["gait"].to_numpy(dtype=object)
    unknown = np.flatnonzero(~np.isin(walked, list(gaits)))
    if len(unknown):
        raise InvalidMeasurementError(f"{path}: column 'gait' row {unknown[0]}: {walked[unknown[0]]!r} is not one of "
                                      f"the model's gaits {list(gaits)}")
    return walked


def risk_as_walked(model: FallingRiskModel, x: np.ndarray, walked: np.ndarray | None) -> np.ndarray:
    """S(a) per row, each gait on the readings it would have: its own if walked, else its typical errors, scaled.

    Parameters
    ----------
    model : FallingRiskModel
    x : ndarray of shape (n_rows, n_measured)
        The readings, NaN where missing (read as the worst case).
    walked : ndarray of str or None
        The gait walked in each row (:func:`load_gaits`). A gait not walked takes
        :func:`~falling_risk.limits.errors_in_other_gait`, as the locomotion layer reads it, and its typical
        readings of any node after the paper's six (its own speed). None, or a model without typical readings:
        every gait is read on the row as it is.

    Returns
    -------
    ndarray of shape (n_rows, n_gaits)
    """
    typical = model.typical_readings
    if walked is None or typical is None:
        return model.risk_batch(x, on_missing="worst_case")
    rows = np.repeat(x[:, None, :], len(model.gaits), axis=1)
    typical_walked = np.array([typical[w][:ERROR_READINGS] for w in walked]).reshape(len(x), ERROR_READINGS)
    for g, gait in enumerate(model.gaits):
        other = walked != gait
        rows[other, g, :ERROR_READINGS] = errors_in_other_gait(x[other, :ERROR_READINGS], typical_walked[other],
                                                               typical[gait][:ERROR_READINGS])
        rows[other, g, len(PAPER_MEASUREMENTS):] = typical[gait][len(PAPER_MEASUREMENTS):]
    gait = np.arange(len(model.gaits))
    return model.risk_batch(rows, on_missing="worst_case")[:, gait, gait]


def summarise(model: FallingRiskModel, time_s: np.ndarray, x: np.ndarray, s: np.ndarray,
              walked: np.ndarray | None = None) -> str:
    """A short text report of S(a) over the sequence (``walked``: the gait of each row, if known)."""
    dt = np.median(np.diff(time_s)) if len(time_s) > 1 else 0.0
    lines = [
        f"Falling Risk over {len(time_s)} samples, {time_s[0]:.2f}-{time_s[-1]:.2f} s "
        f"(CPTs: {model.cpt_source}, gaits: {', '.join(model.gaits)})",
        f"{'gait':<12}{'mean S':>8}{'max S':>8}{'at [s]':>8}{'S > 0.5':>9}",
    ]
    for g, gait in enumerate(model.gaits):
        k = int(np.argmax(s[:, g]))
        lines.append(
            f"{gait:<12}{s[:, g].mean():8.3f}{s[k, g]:8.3f}{time_s[k]:8.2f}{(s[:, g] > 0.5).sum() * dt:8.2f}s"
        )
    safest = np.bincount(np.argmin(s, axis=1), minlength=len(model.gaits)) / len(s)
    lines.append("lowest-risk gait: " + ", ".join(f"{g} {100 * f:.0f} %" for g, f in zip(model.gaits, safest)))
    if walked is not None:
        shares = ", ".join(f"{g} {100 * np.mean(walked == g):.0f} %" for g in model.gaits)
        read = ("on its typical errors x1..x4, scaled as the gait walked reads against its own"
                if model.typical_readings is not None
                else "on the readings of the gait walked (the model has no typical readings)")
        lines.append(f"gait walked: {shares}; a gait not walked is read {read}")
    dropped = ~np.isfinite(x)
    if dropped.any():
        nodes = [model.structure.measured[j] for j in np.flatnonzero(dropped.any(axis=0))]
        lines.append(
            f"sensor dropouts: {int(dropped.any(axis=1).sum())} samples ({', '.join(nodes)}), "
            "evaluated as worst case"
        )
    return "\n".join(lines)


def plot(model: FallingRiskModel, time_s: np.ndarray, x: np.ndarray, s: np.ndarray, path: Path) -> None:
    """Measurements relative to x_max, Pr(Y = 1) and S(a) against time, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finite = np.isfinite(x).all(axis=1)
    q = np.full((len(x), len(model.gaits), len(model.structure.factors)), np.nan)
    q[finite] = model.factor_probabilities(x[finite])
    first = model.gaits[0]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    x_max = np.array(model.limits.x_max[first])
    for j, node in enumerate(model.structure.measured):
        axes[0].plot(time_s, np.abs(x[:, j]) / x_max[j], lw=0.8, label=f"|x{j + 1}| ({node})")
    axes[0].set_ylabel(f"|x| / x_max ({first})")
    for i, node in enumerate(model.structure.factors):
        meaning = model.factor_meanings.get(node, "")
        axes[1].plot(time_s, q[:, 0, i], lw=1, label=f"{node}: {meaning}")
    axes[1].set_ylabel(f"Pr(Y = 1) ({first})")
    for g, gait in enumerate(model.gaits):
        axes[2].plot(time_s, s[:, g], lw=1.2, label=gait)
    axes[2].axhline(0.5, color="grey", ls=":", lw=0.8)
    axes[2].set_ylabel("Falling Risk S(a)")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        for t in time_s[~finite]:
            ax.axvspan(t, t + np.median(np.diff(time_s)), color="red", alpha=0.08, lw=0)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    axes[1].set_ylim(0, 1)
    if model.fall_horizon == STEP:  # the risk of one step: small, and its rise is a factor, not a distance
        axes[2].set_yscale("log")
        lowest = np.nanmin(np.where(s > 0, s, np.nan), initial=1e-3)  # the crawl's can be 1e-5 a step
        axes[2].set_ylim(min(1e-3, 10 ** np.floor(np.log10(lowest))), 1)
    else:
        axes[2].set_ylim(0, 1)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(model_path=DEFAULT_MODEL, measurements_path=DEMO_MEASUREMENTS, out_dir="out") -> str:
    """Evaluate, write ``risk.png`` and ``summary.txt`` into ``out_dir``, return the summary."""
    model = load_model(model_path)
    time_s, x = load_measurements(measurements_path, model.limits.columns)
    walked = load_gaits(measurements_path, model.gaits)
    s = risk_as_walked(model, x, walked)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plot(model, time_s, x, s, out / "risk.png")
    summary = summarise(model, time_s, x, s, walked)
    (out / "summary.txt").write_text(summary + "\n")
    return summary
