"""Progress bars for long jobs, shown on a terminal only (CI logs and pipes stay clean).

>>> bar = progress(total=3, desc="episodes")
>>> bar.update(3); bar.close()
"""

from __future__ import annotations

from tqdm import tqdm


def progress(iterable=None, *, enabled: bool = True, **kwargs) -> tqdm:
    """A tqdm bar, silent off a terminal and when ``enabled`` is False (``falling-risk -q``).

    Parameters
    ----------
    iterable : iterable, optional
        What to iterate over, as for :class:`tqdm.tqdm`.
    enabled : bool
        False: no bar at all, even on a terminal.
    **kwargs
        Passed to :class:`tqdm.tqdm` (``total``, ``desc``, ``unit``, ...).

    Returns
    -------
    tqdm.tqdm
    """
    return tqdm(iterable, disable=None if enabled else True, dynamic_ncols=True, **kwargs)
