"""Save and load a model: a standard network file plus a small metadata file.

``NAME.bifxml`` (XMLBIF, the name pyAgrum reads) or ``NAME.bif`` is written
by pgmpy and reads back in pgmpy and in other BN tools; ``NAME.xmlbif``
files written by earlier versions still load. ``NAME.json`` holds what those
formats cannot: node roles, what each x_i measures with its unit, x_max per
gait (and, for a learned model, the reading typical of each gait and the
counts its CPTs came from), where the CPTs come from, a format version, and
the SHA-256 of the network file.

Each file is written to a temporary file in the same folder and moved into
place with ``os.replace``, so an interrupted save never leaves a half file in
place of a good one. The network file goes first and the metadata last; if a
save is interrupted between the two, the hash no longer matches and loading
fails with an error that says so, instead of pairing new CPTs with old limits.
A network file edited on purpose in another tool is accepted by
:func:`reseal_model`, which checks it and records its new hash.

Loading checks every metadata field's JSON type and value and refuses a
``network_file`` that is not a plain file name in the model's folder; every
problem is an :class:`InvalidModelError` of the form
``<file>: '<dotted.key>' must be ..., got ...``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
from pgmpy.readwrite import BIFReader, BIFWriter, XMLBIFReader, XMLBIFWriter

from falling_risk.errors import InvalidModelError
from falling_risk.limits import GaitLimits, Measurement, check_x_max
from falling_risk.model import FallingRiskModel, is_fall_horizon, is_stability_demand
from falling_risk.network import renormalise_rounded
from falling_risk.structure import NetworkStructure

FORMAT = "falling-risk-model"
FORMAT_VERSION = 1
#: Per network format: the suffix :func:`save_model` writes, then any other
#: suffix :func:`load_model` reads (``.xmlbif``: files of earlier versions).
NETWORK_SUFFIXES = {"xmlbif": (".bifxml", ".xmlbif"), "bif": (".bif",)}
NETWORK_FORMATS = tuple(NETWORK_SUFFIXES)
_METADATA_KEYS = (
    "format", "format_version", "network_file", "network_format", "network_sha256",
    "roles", "gaits", "measurements", "factor_meanings", "cpt_source", "fall_horizon", "stability_demand",
    "cpt_counts",
)


def save_model(model: FallingRiskModel, path, format: str = "xmlbif") -> Path:
    """Write ``model`` to a network file and ``PATH.json``.

    Parameters
    ----------
    model : FallingRiskModel
    path : str or os.PathLike
        The model's path, without a suffix (a ``.json``, ``.bifxml``,
        ``.xmlbif`` or ``.bif`` suffix is dropped).
    format : {"xmlbif", "bif"}
        The network file's format: ``PATH.bifxml`` (XMLBIF) or ``PATH.bif``.

    Returns
    -------
    pathlib.Path
        The metadata file's path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from falling_risk import paper_model, load_model
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> saved = save_model(paper_model(), folder / "default")
    >>> sorted(p.name for p in folder.iterdir())
    ['default.bifxml', 'default.json']
    >>> load_model(saved).cpt_source
    'hand-set'
    """
    if format not in NETWORK_FORMATS:
        raise ValueError(f"format: expected one of {NETWORK_FORMATS}, got {format!r}")
    stem, meta_path = _paths(path)
    network_path = stem.with_name(stem.name + NETWORK_SUFFIXES[format][0])
    text = str(XMLBIFWriter(model.network)) if format == "xmlbif" else str(BIFWriter(model.network))
    structure, typical = model.structure, model.typical_readings
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "network_file": network_path.name,
        "network_format": format,
        "network_sha256": _sha256(text),
        "roles": {
            "measured": list(structure.measured),
            "factors": list(structure.factors),
            "fall": structure.fall,
            "gait": structure.gait,
        },
        "gaits": list(model.gaits),
        "measurements": [
            {
                "node": m.node,
                "quantity": m.quantity,
                "unit": m.unit,
                "x_max": {g: model.limits.x_max[g][i] for g in model.gaits},
                **({"typical": {g: typical[g][i] for g in model.gaits}} if typical else {}),
            }
            for i, m in enumerate(model.limits.measurements)
        ],
        "factor_meanings": model.factor_meanings,
        "cpt_source": model.cpt_source,
        "fall_horizon": model.fall_horizon,
        "stability_demand": model.stability_demand,
        "cpt_counts": None if model.cpt_counts is None else {n: t.tolist() for n, t in model.cpt_counts.items()},
    }
    stem.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(network_path, text)
    _atomic_write(meta_path, _json_text(metadata))
    return meta_path


def load_model(path) -> FallingRiskModel:
    """Read a model written by :func:`save_model`.

    Every field of the metadata is checked, the network file must match the
    SHA-256 the metadata records, and the network must agree with the
    metadata's roles, gaits and limits. CPT columns that sum to 1 only within
    the rounding of a 6-digit table (a file re-saved by pyAgrum) are
    renormalised with a :class:`falling_risk.errors.RoundedTableWarning`.

    Parameters
    ----------
    path : str or os.PathLike
        The model's path, with or without a suffix (``.json``, ``.bifxml``,
        ``.xmlbif``, ``.bif``).

    Returns
    -------
    FallingRiskModel

    Raises
    ------
    InvalidModelError
        Naming the file and the field, for anything that is not a model
        written by :func:`save_model` (or resealed by :func:`reseal_model`).
    """
    return _read(path, check_hash=True).model


def reseal_model(path) -> Path:
    """Accept a network file edited in another tool: check it, then record its SHA-256.

    The network file is loaded with every check of :func:`load_model` except
    the hash (its parse, its CPTs, and its agreement with the metadata's
    roles, gaits and limits); then the metadata's ``network_sha256`` is
    rewritten, atomically, as :func:`save_model` writes. Counts
    (``cpt_counts``) that no longer give the edited CPTs are dropped.

    Parameters
    ----------
    path : str or os.PathLike
        The model's path, as for :func:`load_model`.

    Returns
    -------
    pathlib.Path
        The metadata file's path.

    Raises
    ------
    InvalidModelError
        If the edited pair is not a model; the metadata is then unchanged.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from falling_risk import paper_model, load_model
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = save_model(paper_model(), folder / "m")
    >>> round(load_model(folder / "m").risk([0.0] * 6)["biped"], 4)
    0.0228
    >>> network = folder / "m.bifxml"   # edited in another tool: Y1's leak 0.01 -> 0.02
    >>> _ = network.write_text(network.read_text().replace("0.99 0.01", "0.98 0.02", 1))
    >>> load_model(folder / "m")
    Traceback (most recent call last):
        ...
    falling_risk.errors.InvalidModelError: .../m.bifxml: content does not match the SHA-256 in m.json ...
    >>> reseal_model(folder / "m").name
    'm.json'
    >>> round(load_model(folder / "m").risk([0.0] * 6)["biped"], 4)
    0.0267
    """
    saved = _read(path, check_hash=False, stale_counts_ok=True)
    metadata = {**saved.metadata, "network_sha256": _sha256(saved.text)}
    if saved.model.cpt_counts is None:  # an edited CPT is no longer what its counts give: they go
        metadata["cpt_counts"] = None
    _atomic_write(saved.meta_path, _json_text(metadata))
    return saved.meta_path


class _Saved(NamedTuple):
    model: FallingRiskModel
    metadata: dict
    meta_path: Path
    text: str


def _read(path, check_hash: bool, stale_counts_ok: bool = False) -> _Saved:
    """Load the model at ``path``; ``check_hash=False`` skips only the SHA-256 check, ``stale_counts_ok=True``
    loads the model without its counts where they do not give its CPTs."""
    _, meta_path = _paths(path)
    metadata = _read_json(meta_path)
    meta = _Fields(metadata, meta_path)
    meta.value("format", f"the string {FORMAT!r}", lambda v: v == FORMAT)
    version = meta.value("format_version", "an integer", _is_integer)
    if version != FORMAT_VERSION:
        raise InvalidModelError(
            f"{meta_path}: unknown 'format_version' {version} (this version reads {FORMAT_VERSION})"
        )
    meta.only(_METADATA_KEYS)
    network_format = meta.value("network_format", f"one of {list(NETWORK_FORMATS)}", NETWORK_FORMATS.__contains__)
    suffixes = NETWORK_SUFFIXES[network_format]
    network_name = meta.value(
        "network_file",
        f"a plain file name (no folder: the file lies beside {meta_path.name}) ending in {' or '.join(suffixes)}",
        lambda v: _is_plain_file_name(v) and Path(v).suffix in suffixes,
    )
    sha256 = meta.value("network_sha256", "64 lowercase hexadecimal digits", _is_sha256)
    roles, limits, cpt_source, factor_meanings, typical_readings = _read_metadata(meta)
    cpt_counts = _read_counts(meta)
    fall_horizon = meta.data.get("fall_horizon")  # optional: files written before 2026-12-24 have none
    if not is_fall_horizon(fall_horizon):
        raise InvalidModelError(f"{meta_path}: 'fall_horizon' must be \"step\", a positive number of seconds "
                                f"or null, got {_shown(fall_horizon)}")
    stability_demand = meta.data.get("stability_demand")  # optional: files written before 2026-12-24 have none
    if not is_stability_demand(stability_demand):
        raise InvalidModelError(f"{meta_path}: 'stability_demand' must be a number in (0, 1] or null, "
                                f"got {_shown(stability_demand)}")

    network_path = meta_path.parent / network_name
    text = _read_text(network_path)
    if check_hash and _sha256(text) != sha256:
        raise InvalidModelError(
            f"{network_path}: content does not match the SHA-256 in {meta_path.name} "
            "(truncated, edited, or a save was interrupted between the two files; "
            "if it was edited on purpose in another tool, check it and run falling_risk.reseal_model)"
        )
    network = _read_network(text, network_format, network_path)
    renormalise_rounded(network, str(network_path))
    with _named(f"{network_path} (with {meta_path.name})"):
        structure = NetworkStructure(
            **roles, parents={node: _parents(network, node) for node in network.nodes()}
        )
        model = FallingRiskModel(
            network, structure, limits, cpt_source=cpt_source, factor_meanings=factor_meanings,
            fall_horizon=fall_horizon, typical_readings=typical_readings, stability_demand=stability_demand,
        )
        try:
            model.cpt_counts = cpt_counts
        except InvalidModelError:
            if not stale_counts_ok:
                raise
    return _Saved(model, metadata, meta_path, text)


@contextmanager
def _named(source: str):
    """Prefix an InvalidModelError raised inside with ``source``, the file(s) it is about."""
    try:
        yield
    except InvalidModelError as error:
        raise InvalidModelError(f"{source}: {error}") from None


def _read_metadata(meta: "_Fields"):
    """Roles, gait limits, CPT source, factor meanings and typical readings (or None) from the checked metadata."""
    roles = meta.object("roles")
    roles.only(("measured", "factors", "fall", "gait"))
    measured = roles.value("measured", _NAMES, _is_names)
    factors = roles.value("factors", _NAMES, _is_names)
    structure_roles = {
        "measured": tuple(measured),
        "factors": tuple(factors),
        "fall": roles.value("fall", _NAME, _is_name),
        "gait": roles.value("gait", _NAME, _is_name),
    }
    with _named(str(meta.file)):
        NetworkStructure(**structure_roles)  # the roles alone: no node named twice
    gaits = meta.value("gaits", _NAMES, _is_names)
    entries = meta.objects("measurements")
    measurements, x_max, typical = [], {g: [] for g in gaits}, {g: [] for g in gaits}
    for entry in entries:
        entry.only(("node", "quantity", "unit", "x_max", "typical"))
        measurements.append(
            Measurement(entry.value("node", _NAME, _is_name), entry.value("quantity", _TEXT, _is_text),
                        entry.value("unit", _TEXT, _is_text))
        )
        table = entry.object("x_max")
        table.only(gaits)
        for gait in gaits:
            value = table.value(gait, "a number", _is_number)
            x_max[gait].append(check_x_max(value, f"{meta.file}: '{table.name(gait)}'"))
        if "typical" in entry.data:  # optional: files written before 2026-12-24 have none
            table = entry.object("typical")
            table.only(gaits)
            for gait in gaits:
                typical[gait].append(table.value(gait, "a finite number", _is_finite_number))
    described = sum("typical" in entry.data for entry in entries)
    if described not in (0, len(entries)):
        raise InvalidModelError(f"{meta.file}: 'measurements' must give a 'typical' reading for every node or none, "
                                f"got {described} of {len(entries)}")
    nodes = [m.node for m in measurements]
    if nodes != measured:
        raise InvalidModelError(
            f"{meta.file}: 'measurements' must describe the nodes of 'roles.measured' {measured} in that order, "
            f"got {nodes}"
        )
    meanings = meta.object("factor_meanings")
    meanings.only(factors)
    factor_meanings = {y: meanings.value(y, _TEXT, _is_text) for y in factors if y in meanings.data}
    cpt_source = meta.value("cpt_source", _TEXT, _is_text)
    return (structure_roles, GaitLimits(tuple(measurements), x_max), cpt_source, factor_meanings,
            typical if described else None)


def _read_counts(meta: "_Fields") -> dict | None:
    """``cpt_counts`` (optional: files written before 2026-12-24 have none), as arrays; the model checks them."""
    counts = meta.data.get("cpt_counts")
    if counts is None:
        return None
    if not isinstance(counts, dict):
        raise InvalidModelError(f"{meta.file}: 'cpt_counts' must be null or an object of node -> nested lists of "
                                f"counts, got {_shown(counts)}")
    tables = {}
    for node, table in counts.items():
        try:
            tables[node] = np.asarray(table, dtype=float) if isinstance(table, list) else None
        except (TypeError, ValueError):  # ragged, or not numbers
            tables[node] = None
        if tables[node] is None:
            raise InvalidModelError(f"{meta.file}: 'cpt_counts.{node}' must be nested lists of numbers, one level "
                                    f"per parent and one for the node's 2 states, got {_shown(table)}")
    return tables


def _paths(path) -> tuple[Path, Path]:
    """(stem, metadata path) for a path given with or without a suffix."""
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidModelError(f"path: expected a str or os.PathLike naming a model, got {path!r}")
    path = Path(path)
    if path.suffix in (".json", *(s for suffixes in NETWORK_SUFFIXES.values() for s in suffixes)):
        path = path.with_suffix("")
    if path.name in ("", ".", "..") or "\0" in str(path):
        raise InvalidModelError(f"path: {str(path)!r} does not name a model file")
    return path, path.with_name(path.name + ".json")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _json_text(metadata: dict) -> str:
    return json.dumps(metadata, indent=2) + "\n"


def _read_json(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidModelError(f"{path}: model metadata file not found") from None
    except OSError as error:
        raise InvalidModelError(f"{path}: cannot read the model metadata file ({error})") from None
    except (ValueError, RecursionError) as error:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise InvalidModelError(f"{path}: not valid JSON ({error})") from None


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidModelError(f"{path}: network file not found") from None
    except UnicodeDecodeError as error:
        raise InvalidModelError(f"{path}: not UTF-8 text ({error})") from None
    except OSError as error:
        raise InvalidModelError(f"{path}: cannot read the network file ({error})") from None


def _read_network(text: str, network_format: str, path: Path):
    try:
        if network_format == "xmlbif":
            return XMLBIFReader(string=text).get_model()
        return BIFReader(string=text).get_model()
    # pgmpy's readers raise whatever their parsers meet (XML, pyparsing, numpy,
    # dict errors) on text that is not a network: all of it means the same here.
    except Exception as error:
        raise InvalidModelError(f"{path}: not a readable {network_format} network ({error!r})") from None


def _parents(network, node: str) -> tuple[str, ...]:
    """A node's parents in its CPT's evidence order (the order the file gives)."""
    cpd = network.get_cpds(node)
    return tuple(cpd.variables[1:]) if cpd is not None else tuple(network.get_parents(node))


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file private (0600); keep the mode of the file replaced.
        os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else 0o644)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# What each metadata value must be: a description for the message, and a test.
_NAME = "a non-empty string"
_NAMES = "a non-empty list of distinct non-empty strings"
_TEXT = "a string"


def _is_name(value) -> bool:
    return isinstance(value, str) and value != ""


def _is_names(value) -> bool:
    return (isinstance(value, list) and len(value) > 0 and all(_is_name(v) for v in value)
            and len(set(value)) == len(value))


def _is_text(value) -> bool:
    return isinstance(value, str)


def _is_integer(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_finite_number(value) -> bool:
    return _is_number(value) and math.isfinite(value)


def _is_sha256(value) -> bool:
    return isinstance(value, str) and re.fullmatch("[0-9a-f]{64}", value) is not None


def _is_plain_file_name(value) -> bool:
    return (isinstance(value, str) and value.isprintable() and value not in ("", ".", "..")
            and not any(c in value for c in "/\\"))


_JSON_TYPES = {bool: "the boolean ", int: "the number ", float: "the number ", str: "the string ",
               list: "the list ", dict: "the object "}


def _shown(value) -> str:
    """A JSON value as the message shows it: its type and its (shortened) JSON text."""
    text = json.dumps(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return _JSON_TYPES.get(type(value), "") + text


class _Fields:
    """One JSON object of the metadata, read strictly: every error names the file and the dotted key."""

    def __init__(self, data, file: Path, where: str = ""):
        if not isinstance(data, dict):
            raise InvalidModelError(f"{file}: the metadata must be a JSON object, got {_shown(data)}")
        self.data, self.file, self.where = data, file, where

    def name(self, key: str) -> str:
        """The dotted name of ``key``."""
        return f"{self.where}.{key}" if self.where else key

    def value(self, key: str, expected: str, test: Callable[[object], bool]):
        """The value of ``key``, or an error if it is missing or fails ``test``."""
        if key not in self.data:
            raise InvalidModelError(f"{self.file}: missing key '{self.name(key)}'")
        value = self.data[key]
        if not test(value):
            raise InvalidModelError(f"{self.file}: '{self.name(key)}' must be {expected}, got {_shown(value)}")
        return value

    def object(self, key: str) -> "_Fields":
        """The JSON object at ``key``."""
        return _Fields(self.value(key, "a JSON object", lambda v: isinstance(v, dict)), self.file, self.name(key))

    def objects(self, key: str) -> list["_Fields"]:
        """The non-empty list of JSON objects at ``key``."""
        items = self.value(
            key, "a non-empty list of JSON objects",
            lambda v: isinstance(v, list) and len(v) > 0 and all(isinstance(i, dict) for i in v),
        )
        return [_Fields(item, self.file, f"{self.name(key)}[{i}]") for i, item in enumerate(items)]

    def only(self, keys) -> None:
        """Refuse keys other than ``keys`` (a misspelt key would otherwise be ignored)."""
        unknown = sorted(set(self.data) - set(keys))
        if unknown:
            raise InvalidModelError(
                f"{self.file}: unknown key '{self.name(unknown[0])}' (expected keys: {', '.join(keys)})"
            )
