"""Saved model files to edit and break, for the persistence, interchange and hostile-file tests."""

import hashlib
import json
from pathlib import Path

import numpy as np
from pgmpy.factors.discrete import TabularCPD
from pgmpy.readwrite import XMLBIFWriter

from falling_risk import paper_model, save_model


def saved(folder, model=None, format="xmlbif"):
    """Save ``model`` (default: the paper model) as ``folder/m``; return (network path, metadata path)."""
    meta = save_model(model or paper_model(), Path(folder) / "m", format=format)
    return Path(folder) / json.loads(meta.read_text())["network_file"], meta


def edit_metadata(meta_path, edit):
    """Apply ``edit`` to the parsed metadata and write it back (NaN and inf as JSON tokens)."""
    data = json.loads(meta_path.read_text())
    edit(data)
    meta_path.write_text(json.dumps(data))


def set_network_hash(network_path, meta_path):
    """Record the network file's current hash, as if resealed without the checks."""
    text = network_path.read_text(encoding="utf-8", errors="replace")
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    edit_metadata(meta_path, lambda data: data.update(network_sha256=digest))


def with_cpt(network, node, values):
    """A copy of ``network`` whose CPT of ``node`` has ``values`` (pgmpy's 2-D layout)."""
    network = network.copy()
    old = network.get_cpds(node)
    network.remove_cpds(old)
    network.add_cpds(TabularCPD(node, old.variable_card, values, evidence=old.variables[1:] or None,
                                evidence_card=list(old.cardinality[1:]) or None, state_names=old.state_names))
    return network


def rounded_network_text(network, digits=6):
    """XMLBIF of ``network`` with every probability written to ``digits`` significant digits, as pyAgrum does."""
    for cpd in network.get_cpds():
        rounded = np.vectorize(lambda v: float(f"{v:.{digits}g}"))(cpd.get_values())
        network = with_cpt(network, cpd.variable, rounded)
    return str(XMLBIFWriter(network))
