"""Streaming counts on disk: written whole or not at all, read back with every field checked.

An online-learning run saves its counts after every episode, so that a
crash loses at most the episode under way; the same file carries the
run's ``state`` (how many runs it has counted, and what is needed to go
on), so that the counts and what they include are one record. The file is written beside its
destination and renamed over it (``os.replace``, atomic on POSIX), so a
crash while writing leaves the previous checkpoint as it was, never half
of a new one. Reading checks the format, the structure and every table's
shape and values, and names the field that is wrong.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from falling_risk.errors import InvalidModelError
from falling_risk.structure import NetworkStructure
from learning.online.counts import StreamingCounts

FORMAT, FORMAT_VERSION = "falling-risk-streaming-counts", 1


def save_counts(counts: StreamingCounts, path, state: dict | None = None) -> Path:
    """Write ``counts`` (the counts, the prior, the forgetting factor, the structure) to ``path`` (.npz).

    Parameters
    ----------
    counts : StreamingCounts
    path : str or os.PathLike
        The file; its suffix becomes ``.npz``.
    state : dict, optional
        JSON-ready data written with the counts (:func:`load_checkpoint` reads it back).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from falling_risk import paper_model
    >>> model = paper_model()
    >>> counts = StreamingCounts(model.structure, model.gaits, forgetting=0.999)
    >>> saved = save_counts(counts, pathlib.Path(tempfile.mkdtemp()) / "counts")
    >>> load_counts(saved).forgetting
    0.999
    """
    path = Path(path).with_suffix(".npz")
    structure = counts.structure
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "gaits": list(counts.gaits), "state": state or {},
            "forgetting": counts.forgetting, "n_rows": counts.n_rows,
            "structure": {"measured": list(structure.measured), "factors": list(structure.factors),
                          "parents": {node: list(p) for node, p in structure.parents.items()},
                          "fall": structure.fall, "gait": structure.gait}}
    arrays = {f"counts_{node}": table for node, table in counts.counts.items()}
    arrays |= {f"prior_{node}": table for node, table in counts.prior.items()}
    return write_whole(path, lambda file: np.savez(file, meta=np.array(json.dumps(meta)), **arrays))


def write_whole(path, write) -> Path:
    """Write a file beside ``path`` with ``write(binary file)``, flush it to disk, and rename it over ``path``.

    A crash or an error while writing leaves what ``path`` held before.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    write : callable
        Writes the whole content to the open binary file it is given.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    with open(partial, "wb") as file:
        write(file)
        file.flush()
        os.fsync(file.fileno())
    os.replace(partial, path)
    return path


def load_counts(path) -> StreamingCounts:
    """Read counts written by :func:`save_counts`, checked as :func:`load_checkpoint` checks them.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npz`` file.

    Returns
    -------
    StreamingCounts
    """
    return load_checkpoint(path)[0]


def load_checkpoint(path) -> tuple[StreamingCounts, dict]:
    """Read counts and the state written with them by :func:`save_counts`.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npz`` file.

    Returns
    -------
    counts : StreamingCounts
    state : dict
        As it was given to :func:`save_counts` (empty if none was).

    Raises
    ------
    InvalidModelError
        Naming the file and what is wrong: not such a file, another format or version, a structure that is
        not valid, a table missing or of the wrong shape, counts that are negative or not finite, or a state
        that is not a mapping.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
        meta = json.loads(str(arrays.pop("meta")))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as error:
        raise InvalidModelError(f"{path}: not a streaming-counts file ({error})") from error
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise InvalidModelError(f"{path}: format: expected {FORMAT} version {FORMAT_VERSION}")
    try:
        structure = NetworkStructure(**meta["structure"])
        counts = StreamingCounts(structure, tuple(meta["gaits"]),
                                 prior={node: arrays[f"prior_{node}"] for node in (*structure.factors,
                                                                                   structure.fall)},
                                 forgetting=meta["forgetting"])
    except (InvalidModelError, KeyError, TypeError, ValueError) as error:
        raise InvalidModelError(f"{path}: structure, gaits, forgetting or prior: {error}") from error
    for node, table in counts.counts.items():
        stored = arrays.get(f"counts_{node}")
        if stored is None or stored.shape != table.shape:
            raise InvalidModelError(f"{path}: counts of {node!r}: expected shape {table.shape}, "
                                    f"got {None if stored is None else stored.shape}")
        if not np.isfinite(stored).all() or (stored < 0).any():
            raise InvalidModelError(f"{path}: counts of {node!r}: must be finite and non-negative")
        counts.counts[node] = stored.astype(float)
    n_rows = meta.get("n_rows")
    if not (isinstance(n_rows, (int, float)) and np.isfinite(n_rows) and n_rows >= 0):
        raise InvalidModelError(f"{path}: n_rows: expected a non-negative number, got {n_rows!r}")
    counts.n_rows = float(n_rows)
    state = meta.get("state", {})
    if not isinstance(state, dict):
        raise InvalidModelError(f"{path}: state: expected a mapping, got {type(state).__name__}")
    return counts, state
