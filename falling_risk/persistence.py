"""Save and load a model: a standard network file plus a small metadata file.

``NAME.xmlbif`` (or ``NAME.bif``) is written by pgmpy and reads back in pgmpy
and in other BN tools. ``NAME.json`` holds what those formats cannot: node
roles, what each x_i measures with its unit, x_max per gait, where the CPTs
come from, a format version, and the SHA-256 of the network file.

Each file is written to a temporary file in the same folder and moved into
place with ``os.replace``, so an interrupted save never leaves a half file in
place of a good one. The network file goes first and the metadata last; if a
save is interrupted between the two, the hash no longer matches and loading
fails with an error that says so, instead of pairing new CPTs with old limits.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from xml.etree.ElementTree import ParseError

from pgmpy.readwrite import BIFReader, BIFWriter, XMLBIFReader, XMLBIFWriter

from falling_risk.errors import InvalidModelError
from falling_risk.limits import GaitLimits, Measurement
from falling_risk.model import FallingRiskModel
from falling_risk.structure import NetworkStructure

FORMAT = "falling-risk-model"
FORMAT_VERSION = 1
NETWORK_FORMATS = ("xmlbif", "bif")


def _paths(path) -> tuple[Path, Path]:
    """(stem, metadata path) for a path given with or without a suffix."""
    path = Path(path)
    if path.suffix in (".json", *(f".{f}" for f in NETWORK_FORMATS)):
        path = path.with_suffix("")
    return path, path.with_suffix(".json")


def _network_text(model: FallingRiskModel, format: str) -> str:
    if format == "xmlbif":
        return str(XMLBIFWriter(model.network))
    return str(BIFWriter(model.network))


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


def save_model(model: FallingRiskModel, path, format: str = "xmlbif") -> Path:
    """Write ``model`` to ``PATH.<format>`` and ``PATH.json``; return the metadata path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from falling_risk import paper_model, load_model
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> saved = save_model(paper_model(), folder / "default")
    >>> sorted(p.name for p in folder.iterdir())
    ['default.json', 'default.xmlbif']
    >>> load_model(saved).cpt_source
    'hand-set'
    """
    if format not in NETWORK_FORMATS:
        raise ValueError(f"format: expected one of {NETWORK_FORMATS}, got {format!r}")
    stem, meta_path = _paths(path)
    network_path = stem.with_suffix(f".{format}")
    text = _network_text(model, format)
    structure = model.structure
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "network_file": network_path.name,
        "network_format": format,
        "network_sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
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
            }
            for i, m in enumerate(model.limits.measurements)
        ],
        "factor_meanings": model.factor_meanings,
        "cpt_source": model.cpt_source,
    }
    stem.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(network_path, text)
    _atomic_write(meta_path, json.dumps(metadata, indent=2) + "\n")
    return meta_path


def load_model(path) -> FallingRiskModel:
    """Read a model written by :func:`save_model` (path with or without suffix)."""
    _, meta_path = _paths(path)
    try:
        metadata = json.loads(meta_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidModelError(f"{meta_path}: model metadata file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise InvalidModelError(f"{meta_path}: not valid JSON ({error})") from None
    meta = _Fields(metadata, meta_path)
    if meta.get("format") != FORMAT:
        raise InvalidModelError(f"{meta_path}: 'format' is {metadata.get('format')!r}, expected {FORMAT!r}")
    if meta.get("format_version") != FORMAT_VERSION:
        raise InvalidModelError(
            f"{meta_path}: unknown 'format_version' {metadata.get('format_version')!r} "
            f"(this version reads {FORMAT_VERSION})"
        )
    network_format = meta.get("network_format")
    if network_format not in NETWORK_FORMATS:
        raise InvalidModelError(f"{meta_path}: unknown 'network_format' {network_format!r}")
    network_path = meta_path.parent / meta.get("network_file")
    try:
        text = network_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidModelError(f"{network_path}: network file not found") from None
    if hashlib.sha256(text.encode("utf-8")).hexdigest() != meta.get("network_sha256"):
        raise InvalidModelError(
            f"{network_path}: content does not match the SHA-256 in {meta_path.name} "
            "(truncated, edited, or a save was interrupted between the two files)"
        )
    network = _read_network(text, network_format, network_path)
    roles = _Fields(meta.get("roles"), meta_path, "roles")
    measured = tuple(roles.get("measured"))
    structure = NetworkStructure(
        measured=measured,
        factors=tuple(roles.get("factors")),
        parents={node: _parents(network, node) for node in network.nodes()},
        fall=roles.get("fall"),
        gait=roles.get("gait"),
    )
    measurements = [_Fields(m, meta_path, "measurements") for m in meta.get("measurements")]
    gaits = meta.get("gaits")
    limits = GaitLimits(
        tuple(Measurement(m.get("node"), m.get("quantity"), m.get("unit")) for m in measurements),
        {g: tuple(_Fields(m.get("x_max"), meta_path, "x_max").get(g) for m in measurements) for g in gaits},
    )
    return FallingRiskModel(
        network,
        structure,
        limits,
        cpt_source=meta.get("cpt_source"),
        factor_meanings=meta.get("factor_meanings"),
    )


def _parents(network, node: str) -> tuple[str, ...]:
    """A node's parents in its CPT's evidence order (the order the file gives)."""
    cpd = network.get_cpds(node)
    return tuple(cpd.variables[1:]) if cpd is not None else tuple(network.get_parents(node))


def _read_network(text: str, network_format: str, path: Path):
    try:
        if network_format == "xmlbif":
            return XMLBIFReader(string=text).get_model()
        return BIFReader(string=text).get_model()
    except (ParseError, ValueError, KeyError, IndexError, AttributeError, TypeError) as error:
        raise InvalidModelError(f"{path}: not a readable {network_format} network ({error!r})") from None


class _Fields:
    """Dictionary access that names the file and key of anything missing."""

    def __init__(self, data, path: Path, where: str = ""):
        if not isinstance(data, dict):
            raise InvalidModelError(f"{path}: {where or 'metadata'} must be a JSON object, got {data!r}")
        self._data, self._path, self._where = data, path, where

    def get(self, key: str):
        if key not in self._data:
            prefix = f"{self._where}." if self._where else ""
            raise InvalidModelError(f"{self._path}: missing key '{prefix}{key}'")
        return self._data[key]
