"""Delayed labels: a row's Z becomes known only once its horizon has passed, or a fall ends it.

A row read at time t says Z = 1 if the robot falls within its horizon and
Z = 0 if it stands through it. The horizon is either a time (t, t + h], h
per gait or for all, or the time step k the row was read at: until the next
row, the next decision point (``horizon_s=None``). While it runs, a row
therefore waits in a bounded buffer until one of the two is known:

* its horizon ends with no fall (the clock passes t + h, or the next row
  comes): Z = 0;
* a fall at t_f: Z = 1 for every row waiting with t_f within its horizon
  (every row, for the time step k), at once;
* the episode ends without a fall before its horizon ends (the goal, the
  time limit): what would have come is unknown, and the row is dropped, counted.

Nothing is guessed: only labelled rows come out. A reading that is NaN or
infinite, or a gait not of the model, is skipped and counted rather than
stored (a sensor dropout must not stop the robot, and must never be
counted into a table). When the buffer is full the oldest waiting row is
dropped, counted, to make room.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass
class LabelCounts:
    """What became of the rows offered to :class:`DelayedLabels`.

    Parameters
    ----------
    labelled, falls : int
        Rows released with their Z, and of them those with Z = 1.
    skipped_non_finite, skipped_gait : int
        Rows refused for a NaN or infinite reading, or for a gait the model does not know.
    dropped_unfinished, dropped_full : int
        Rows whose horizon an episode's end cut short, and rows pushed out of a full buffer.
    """

    labelled: int = 0  #: rows released with their Z
    falls: int = 0  #: of them, rows with Z = 1
    skipped_non_finite: int = 0  #: rows refused for a NaN or infinite reading
    skipped_gait: int = 0  #: rows refused for a gait the model does not know
    dropped_unfinished: int = 0  #: rows whose horizon an episode's end cut short
    dropped_full: int = 0  #: rows pushed out of a full buffer


class DelayedLabels:
    """Hold rows until their Z is known, then release them as training-table rows.

    Parameters
    ----------
    measured : tuple of str
        The measured nodes, the order of the readings.
    gaits : tuple of str
        The gaits a row may have.
    horizon_s : float, mapping of str to float, or None
        Z = a fall within this long after the row [s], for every gait or per gait; positive. Rows are
        released in the order they came, so with horizons that differ by gait a row may wait past its
        horizon for an older one (its label is the same). None: a fall before the next row.
    capacity : int
        The most rows waiting at once.

    Attributes
    ----------
    counts : LabelCounts

    Examples
    --------
    >>> labels = DelayedLabels(("X1", "X2"), ("biped",), horizon_s=1.0)
    >>> for t in (0.0, 0.5, 1.0):
    ...     kept = labels.add(t, [0.01, 0.02], "biped")
    >>> labels.advance(1.2)  # the row of 0.0 s stood through 1.0 s: Z = 0
    >>> kept = labels.add(1.5, [0.03, 0.02], "biped")
    >>> labels.fall(1.8)  # within the horizons of the rows of 1.0 and 1.5 s, past that of 0.5 s
    >>> labels.take()[["time_s", "Z"]].to_numpy().tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 1.0], [1.5, 1.0]]
    """

    def __init__(self, measured: tuple[str, ...], gaits: tuple[str, ...], horizon_s, capacity: int = 10_000):
        self.until_next_row = horizon_s is None
        horizons = dict(horizon_s) if isinstance(horizon_s, Mapping) else dict.fromkeys(gaits, horizon_s or np.inf)
        for gait in gaits:
            value = horizons.get(gait)
            if not (isinstance(value, (int, float)) and value > 0 and (np.isfinite(value) or self.until_next_row)):
                raise ValueError(f"horizon_s of {gait!r}: a positive number of seconds, got {value!r}")
        if not (isinstance(capacity, int) and capacity > 0):
            raise ValueError(f"capacity: a positive integer, got {capacity!r}")
        self.measured, self.gaits = tuple(measured), tuple(gaits)
        self.horizon_s, self.capacity = {gait: float(horizons[gait]) for gait in self.gaits}, capacity
        self.counts = LabelCounts()
        self._waiting: deque = deque()  # (time_s, readings, gait, end of its horizon [s]), oldest first
        self._ready: list = []  # (time_s, readings, gait, Z), in the order they were read
        self._last_s = -np.inf

    @property
    def waiting(self) -> int:
        """How many rows wait for their label."""
        return len(self._waiting)

    @property
    def ready(self) -> int:
        """How many labelled rows wait for :meth:`take`."""
        return len(self._ready)

    def add(self, time_s: float, readings, gait: str) -> bool:
        """Offer one row; whether it was kept (see the module docstring for why not).

        Parameters
        ----------
        time_s : float
            When it was read [s], on the episode's clock.
        readings : array_like
            One reading per measured node.
        gait : str
            The gait in use.

        Returns
        -------
        bool
            False for a row skipped (a reading not finite, an unknown gait).

        Raises
        ------
        ValueError
            If ``time_s`` is not finite, or earlier than the clock so far (the stream must not go back), or
            the readings are not one per measured node.
        """
        self._tick(time_s)
        readings = np.asarray(readings, dtype=float)
        if readings.shape != (len(self.measured),):
            raise ValueError(f"readings: expected {len(self.measured)} ({list(self.measured)}), "
                             f"got shape {readings.shape}")
        if self.until_next_row:  # the rows before this one stood until it: their time step is over
            while self._waiting:
                self._release(self._waiting.popleft(), 0)
        if not np.isfinite(readings).all():
            self.counts.skipped_non_finite += 1
            return False
        if gait not in self.gaits:
            self.counts.skipped_gait += 1
            return False
        if len(self._waiting) == self.capacity:
            self._waiting.popleft()
            self.counts.dropped_full += 1
        self._waiting.append((float(time_s), readings, gait, float(time_s) + self.horizon_s[gait]))
        return True

    def advance(self, time_s: float) -> None:
        """The robot still stands: rows whose horizon ends by then get Z = 0.

        Parameters
        ----------
        time_s : float
            The episode's clock [s].
        """
        self._tick(time_s)
        while self._waiting and self._waiting[0][3] <= time_s:
            self._release(self._waiting.popleft(), 0)

    def fall(self, time_s: float) -> None:
        """The episode ended by a fall: rows whose horizon ended before get Z = 0, all others Z = 1, at once.

        Parameters
        ----------
        time_s : float
            When it fell [s].
        """
        self._tick(time_s)
        while self._waiting:
            row = self._waiting.popleft()
            self._release(row, int(row[3] >= time_s))
        self._last_s = -np.inf  # the next episode's clock starts again

    def end(self, time_s: float) -> None:
        """The episode ended without a fall: rows still waiting are dropped, counted.

        Parameters
        ----------
        time_s : float
            When it ended [s].
        """
        self.advance(time_s)
        self.counts.dropped_unfinished += len(self._waiting)
        self._waiting.clear()
        self._last_s = -np.inf

    def take(self) -> pd.DataFrame:
        """The rows labelled since the last call.

        Returns
        -------
        pandas.DataFrame
            Training-table rows (:mod:`learning.base`): the readings, ``gait``, ``Z`` and ``time_s``, in the
            order they were read.
        """
        ready, self._ready = self._ready, []
        readings = np.array([row[1] for row in ready]).reshape(len(ready), len(self.measured))
        table = pd.DataFrame(readings, columns=list(self.measured))
        table["gait"] = pd.Categorical([row[2] for row in ready], categories=list(self.gaits))
        table["Z"] = np.array([row[3] for row in ready], dtype=np.int64)
        table["time_s"] = np.array([row[0] for row in ready], dtype=float)
        return table

    def _release(self, row: tuple, z: int) -> None:
        self._ready.append((*row[:3], z))
        self.counts.labelled += 1
        self.counts.falls += z

    def _tick(self, time_s: float) -> None:
        if not np.isfinite(time_s) or time_s < self._last_s:
            raise ValueError(f"time_s: {time_s!r} is not finite or goes back (the clock is at {self._last_s})")
        self._last_s = float(time_s)
