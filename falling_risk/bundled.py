"""The data that ships with the toolkit: models, courses, campaign configs, the demo sequence.

In the repository these files are the top-level ``data/`` folder, the one
copy; a wheel installs the same folder as the package ``falling_risk.data``.
:func:`bundled_path` finds them through :mod:`importlib.resources` in
either case, so nothing depends on where the code was installed.

``DEFAULT_MODEL`` (``data/models/learned``) was learned from falls in the
DART simulation: its S(a) is the probability of a fall during the next time
step k of gait a (``fall_horizon == "step"``), what the locomotion layer's
reward sums over its horizon, and it carries its typical readings and its
stability demand D. ``falling-risk train default --out data/models/learned
--workers 2`` makes it again (about five hours on 2 cores, nearly all of it
the campaign; the episodes go to ``data/models/learned/episodes``, which git
ignores); its evaluation report, calibration curves and campaign config lie
beside it.
``HANDSET_MODEL`` is the paper's Fig. 4 with the hand-set CPTs of
:func:`falling_risk.paper_model`, kept for comparison.

>>> from falling_risk import default_model
>>> default_model().cpt_source.startswith("learned")
True
>>> bundled_path("courses", "flat.toml").is_file()
True
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from falling_risk.model import FallingRiskModel
from falling_risk.persistence import load_model

#: The package that holds the bundled data (the repository's ``data/`` folder).
DATA_PACKAGE = "falling_risk.data"


def bundled_path(*parts: str) -> Path:
    """The path of a bundled file or folder, for example ``bundled_path("courses", "flat.toml")``.

    Parameters
    ----------
    *parts : str
        Path components below the data folder.

    Returns
    -------
    pathlib.Path
        Where the file is (it need not exist: callers name what is missing).

    Raises
    ------
    RuntimeError
        If the package was installed in a form whose files are not on the
        file system (a zipped install), which this toolkit does not support.
    """
    root = files(DATA_PACKAGE)
    if not isinstance(root, Path):
        raise RuntimeError(f"{DATA_PACKAGE}: the bundled data is not on the file system ({root!r}); "
                           "install the wheel unzipped (pip does)")
    return root.joinpath(*parts)


def bundled_names(folder: str) -> list[str]:
    """The names of the TOML files in a bundled folder, for example ``bundled_names("courses")``.

    Parameters
    ----------
    folder : str
        ``"courses"`` or ``"campaigns"``.

    Returns
    -------
    list of str
        File names without ``.toml``, sorted.
    """
    return sorted(p.stem for p in bundled_path(folder).glob("*.toml"))


def toml_file(name_or_path, folder: str, error: type[Exception]) -> Path:
    """A TOML file given by path, or by the name of a bundled one in ``folder``.

    Parameters
    ----------
    name_or_path : str or path
        A path (anything ending in ``.toml``, or that exists), or a bundled name.
    folder : str
        The bundled folder the name is looked up in.
    error : exception class
        Raised, naming the bundled files, for a name that is neither.

    Returns
    -------
    pathlib.Path
    """
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    bundled = bundled_path(folder, f"{name_or_path}.toml")
    if not bundled.exists():
        kind = folder.removesuffix("s")
        raise error(f"{kind} {str(name_or_path)!r}: no such file and no bundled {kind} of that name; "
                    f"bundled {folder} are {bundled_names(folder)}")
    return bundled


DEFAULT_MODEL = bundled_path("models", "learned", "model")
HANDSET_MODEL = bundled_path("models", "paper_handset")
DEMO_MEASUREMENTS = bundled_path("measurements", "demo_walk.csv")


def default_model() -> FallingRiskModel:
    """The shipped model learned in simulation: the default of the demo and of ``falling_risk`` users.

    Returns
    -------
    FallingRiskModel
        ``DEFAULT_MODEL``, loaded and checked.
    """
    return load_model(DEFAULT_MODEL)
