"""Campaigns: many DART episodes in parallel, written as parquet batches that resume.

A campaign config (:mod:`learning.campaign.conditions`) describes how episode
conditions are drawn; :func:`run_campaign` simulates its episodes behind a
:class:`concurrent.futures.Executor`: a local :class:`ProcessPoolExecutor`
by default, or a Dask cluster given its scheduler's address (through
``distributed.Client(address).get_executor()``), so one code path runs on
one machine or many. Every episode builds its own DART world in the worker
(dartpy objects do not pickle) and sends back plain data: its log DataFrame
and its summary.

The output directory holds

* ``batch-NNNNN.parquet``: the logs of batch NNNNN's episodes (episodes
  ``NNNNN * batch_episodes`` onwards), one row per 20 ms with the columns of
  :func:`robot.episode.run_episode`'s log plus ``episode``, ``outcome`` and
  ``diverged``. A batch file is written when all its episodes are done, to
  a temporary name and renamed, so a reader (or a restart) sees a whole
  batch or none of it. The file's metadata carries its episodes' summaries
  and conditions, so the files alone say what is finished.
* ``manifest.json``: the config, and every finished episode's outcome,
  summary and conditions, rewritten (the same way) after every batch.

Started again on the same directory with the same config, a campaign
rebuilds the finished set from the batch files and runs only the batches
that have none: a campaign killed at any point loses at most the episodes
of the batches it had not written, and duplicates none. With another config
it stops with an error listing every key that differs. One campaign process
writes to a directory at a time. A local worker that
dies (the pool breaks) is replaced and the unfinished episodes run again,
up to :data:`MAX_POOL_RESTARTS` times; Dask reschedules them on its own.

An episode whose simulation diverged (:mod:`robot.episode.falls`) is kept, with
outcome ``"diverged"`` and ``diverged`` true, so that the campaign shows how
often it happens; :func:`load_logs` leaves such episodes out unless asked,
which is how training excludes them.

``falling-risk campaign CONFIG --out DIR [--workers N] [--scheduler ADDRESS]``
runs one from the command line, with a progress bar on a terminal, and
prints one line of JSON.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path
from typing import Callable

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from falling_risk.errors import InvalidInputError
from falling_risk.progress import progress as progress_bar
from learning.campaign.conditions import (
    CampaignConfig,
    Conditions,
    InvalidCampaignError,
    episode_conditions,
    load_campaign_config,
)
from robot.episode import run_episode

MANIFEST = "manifest.json"
FORMAT_VERSION = 1
#: Key of the batch file metadata that lists its episodes' summaries and conditions.
METADATA_KEY = b"falling_risk.campaign"
#: How many times a broken local process pool is replaced before the campaign gives up.
MAX_POOL_RESTARTS = 3
#: The columns a campaign puts first in every log row.
ADDED_COLUMNS = ("episode", "outcome", "diverged")


class CampaignMismatchError(InvalidInputError):
    """The output directory holds another campaign; the message lists what differs."""


class EpisodeFailedError(RuntimeError):
    """An episode raised an exception; the message names the episode."""


def run_conditions(conditions: Conditions) -> tuple[pd.DataFrame, dict]:
    """Simulate one episode in this process; return its log and summary (plain, picklable data)."""
    episode = run_episode(conditions.episode_config())
    return episode.log, episode.summary


def batch_path(out_dir, batch: int) -> Path:
    """Where batch ``batch``'s parquet file lives."""
    return Path(out_dir) / f"batch-{batch:05d}.parquet"


def batches(config: CampaignConfig) -> list[range]:
    """The episode indices of every batch, in order."""
    size = config.batch_episodes
    return [range(start, min(start + size, config.episodes)) for start in range(0, config.episodes, size)]


def _write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """``write`` to a hidden temporary file beside ``path``, then rename it onto ``path``."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(temporary)
    os.replace(temporary, path)


def _write_manifest(out_dir: Path, config: CampaignConfig, finished: dict[int, dict]) -> None:
    manifest = {"format_version": FORMAT_VERSION, "config": config.values,
                "episodes": {str(i): finished[i] for i in sorted(finished)}}
    _write_atomically(out_dir / MANIFEST, lambda p: p.write_text(json.dumps(manifest, indent=1), encoding="utf-8"))


def _write_batch(out_dir: Path, config: CampaignConfig, batch: int, results: dict) -> dict[int, dict]:
    """Write one batch's logs as parquet; return its manifest entries by episode."""
    entries, logs = {}, []
    for i in batches(config)[batch]:
        log, summary = results[i]
        diverged = summary["outcome"] == "diverged"
        entries[i] = {**summary, "batch": batch, "diverged": diverged,
                      "conditions": episode_conditions(config, i).record()}
        logs.append(log.assign(episode=i, outcome=summary["outcome"], diverged=diverged))
    frame = pd.concat(logs, ignore_index=True)
    frame = frame[[*ADDED_COLUMNS, *(c for c in frame.columns if c not in ADDED_COLUMNS)]]
    table = pa.Table.from_pandas(frame, preserve_index=False)
    listed = json.dumps({"batch": batch, "episodes": list(entries.values())}).encode()
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), METADATA_KEY: listed})
    floats = [f.name for f in table.schema if pa.types.is_floating(f.type)]
    others = [name for name in table.column_names if name not in floats]
    _write_atomically(batch_path(out_dir, batch), lambda p: pq.write_table(
        table, p, compression="zstd", use_dictionary=others, use_byte_stream_split=floats))
    return entries


def _resume(config: CampaignConfig, out_dir: Path) -> dict[int, dict]:
    """Check the directory holds this campaign (or nothing); return its finished episodes' entries."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = sorted(out_dir.glob("batch-*.parquet"))
    manifest = out_dir / MANIFEST
    if manifest.exists():
        stored = json.loads(manifest.read_text(encoding="utf-8"))
        if stored.get("format_version") != FORMAT_VERSION:
            raise CampaignMismatchError(f"{manifest}: format_version {stored.get('format_version')!r}, this "
                                        f"module writes {FORMAT_VERSION}; write to another directory")
        stored = CampaignConfig.from_stored(stored["config"])
        differences = stored.differences(config)
        if differences:
            raise CampaignMismatchError(
                f"{out_dir}: holds campaign {stored.name!r} made with another config; {len(differences)} key(s) "
                f"differ (the directory's value != the given one): {'; '.join(differences)}. Run it with the "
                f"config it was made with, or write to another directory.")
    elif files:
        raise CampaignMismatchError(f"{out_dir}: has batch files but no {MANIFEST}, so it is not a campaign "
                                    f"directory that can resume; write to another directory")
    for leftover in out_dir.glob(".batch-*.tmp"):
        leftover.unlink()  # a batch being written when the campaign was killed; it runs again
    finished = {}
    for path in files:
        for entry in json.loads(pq.read_schema(path).metadata[METADATA_KEY])["episodes"]:
            finished[entry["conditions"]["episode"]] = entry
    _write_manifest(out_dir, config, finished)
    return finished


@contextmanager
def _executor(workers: int | None, scheduler: str | None):
    """A local process pool of ``workers`` (all cores by default), or a Dask cluster's executor."""
    if scheduler is None:
        pool = ProcessPoolExecutor(max_workers=workers)
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client
    except ImportError:
        raise InvalidCampaignError(f"scheduler {scheduler!r}: a Dask cluster needs the 'cluster' extra "
                                   "(pip install 'falling-risk[cluster]')") from None
    with Client(scheduler) as client:
        pool = client.get_executor()
        try:
            yield pool
        finally:
            pool.shutdown(wait=True)


def _run_pending(pool: Executor, run, config, out_dir, pending: dict, results: dict, finished: dict, bar) -> None:
    """Submit every unfinished episode of the pending batches; write each batch as soon as it is whole."""
    futures = {pool.submit(run, episode_conditions(config, i)): i
               for episodes in pending.values() for i in episodes if i not in results}
    batch_of = {i: b for b, episodes in pending.items() for i in episodes}
    try:
        for future in as_completed(futures):
            i = futures[future]
            try:
                results[i] = future.result()
            except BrokenProcessPool:
                raise
            except Exception as error:
                raise EpisodeFailedError(f"episode {i} of campaign {config.name!r} failed: {error!r}; "
                                         f"its conditions: {episode_conditions(config, i).record()}") from error
            bar.update()
            b = batch_of[i]
            if all(j in results for j in pending[b]):
                finished.update(_write_batch(out_dir, config, b, {j: results.pop(j) for j in pending[b]}))
                del pending[b]
                _write_manifest(out_dir, config, finished)
    finally:
        for future in futures:
            future.cancel()


def run_campaign(config, out_dir, *, workers: int | None = None, scheduler: str | None = None,
                 executor: Executor | None = None, run: Callable[[Conditions], tuple] = run_conditions,
                 progress: bool = True) -> pd.DataFrame:
    """Run every unfinished episode of a campaign; return the manifest's episodes (:func:`load_manifest`).

    Parameters
    ----------
    config : CampaignConfig, or a bundled campaign's name or a TOML path
    out_dir : path
        Batch files and manifest; a directory holding part of this campaign resumes.
    workers : int, optional
        Local worker processes (default: one per core). Ignored with ``scheduler`` or ``executor``.
    scheduler : str, optional
        A Dask scheduler's address (``"tcp://host:8786"``): run the episodes on its cluster.
    executor : concurrent.futures.Executor, optional
        Run the episodes on this executor instead (the caller owns and shuts it down).
    run : callable
        Conditions -> (log, summary) in a worker; :func:`run_conditions` unless testing.
    progress : bool
        A tqdm bar over episodes; it shows only on a terminal in any case.

    Returns
    -------
    pandas.DataFrame
        Every finished episode, one row each, indexed by episode (:func:`load_manifest`).

    Raises
    ------
    CampaignMismatchError
        If ``out_dir`` holds another campaign, or batch files without a manifest.
    EpisodeFailedError
        If an episode raised; the message names it and its conditions.
    RuntimeError
        If the local process pool broke more than :data:`MAX_POOL_RESTARTS` times (or once, with ``executor``).

    Examples
    --------
    >>> import tempfile
    >>> from learning.campaign.conditions import load_campaign_config
    >>> config = load_campaign_config("tiny").updated({"episodes": 2, "duration_s": 0.5})
    >>> with tempfile.TemporaryDirectory() as out:
    ...     episodes = run_campaign(config, out, workers=2)
    ...     logs = load_logs(out)
    >>> episodes.index.tolist(), logs["episode"].unique().tolist()
    ([0, 1], [0, 1])
    """
    config = config if isinstance(config, CampaignConfig) else load_campaign_config(config)
    out_dir = Path(out_dir)
    finished = _resume(config, out_dir)
    pending = {b: episodes for b, episodes in enumerate(batches(config)) if not set(episodes) <= set(finished)}
    results: dict[int, tuple] = {}  # done, waiting for the rest of their batch
    restarts = 0
    with progress_bar(total=config.episodes, initial=len(finished), unit="episode", desc=config.name,
                      enabled=progress) as bar:
        while pending:
            try:
                if executor is not None:
                    _run_pending(executor, run, config, out_dir, pending, results, finished, bar)
                else:
                    with _executor(workers, scheduler) as pool:
                        _run_pending(pool, run, config, out_dir, pending, results, finished, bar)
            except BrokenProcessPool as error:
                if executor is not None or restarts == MAX_POOL_RESTARTS:
                    raise RuntimeError(f"campaign {config.name!r}: a worker process died and the pool broke "
                                       f"{restarts + 1} time(s); finished batches are kept in {out_dir}, run "
                                       f"again to resume") from error
                restarts += 1
    return load_manifest(out_dir)


def load_manifest(out_dir) -> pd.DataFrame:
    """The finished episodes, one row each, indexed by episode: summary, batch, diverged, conditions.

    Parameters
    ----------
    out_dir : str or os.PathLike
        A campaign's output directory, holding its ``manifest.json``.

    Returns
    -------
    pandas.DataFrame
        One row per finished episode, indexed by ``episode``: the summary's columns (``outcome`` among them),
        ``batch``, ``diverged`` and ``conditions`` (:meth:`Conditions.record`).
    """
    manifest = json.loads((Path(out_dir) / MANIFEST).read_text(encoding="utf-8"))
    rows = [{**entry, "episode": int(i)} for i, entry in manifest["episodes"].items()]
    return pd.DataFrame(rows, columns=None if rows else ["episode"]).set_index("episode").sort_index()


def load_logs(out_dir, include_diverged: bool = False) -> pd.DataFrame:
    """Every finished episode's log rows, from the batch files; diverged episodes only if asked.

    Training reads through this, so a diverged simulation (not a fall the
    robot could have had) never becomes a training row.

    Parameters
    ----------
    out_dir : str or os.PathLike
        A campaign's output directory.
    include_diverged : bool
        Keep the rows of episodes whose simulation diverged.

    Returns
    -------
    pandas.DataFrame
        The log rows (``episode``, ``outcome``, ``diverged``, then the episode log's columns), sorted by
        episode and time.

    Raises
    ------
    FileNotFoundError
        If the directory holds no batch file.
    """
    files = sorted(str(p) for p in Path(out_dir).glob("batch-*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out_dir}: no batch files; run the campaign first")
    dataset = ds.dataset(files, format="parquet")
    table = dataset.to_table(filter=None if include_diverged else ~ds.field("diverged"))
    return table.to_pandas().sort_values(["episode", "time_s"], ignore_index=True)
