"""The ``metadata_props`` of an exported railseg network (written by export, checked by runtime).

All values are strings; lists and the model config are JSON.
"""

from __future__ import annotations

import json

from railseg.classes import CLASSES
from railseg.net.config import NetConfig, conv_scales
from railseg.net.inputs import FEATURES
from railseg.net.voxels import input_names

FORMAT_VERSION = "1"
META_KEYS = {
    "format": "railseg.format_version",
    "preset": "railseg.preset",
    "classes": "railseg.class_names",
    "codes": "railseg.las_codes",
    "voxels": "railseg.voxel_sizes",
    "features": "railseg.features",
    "inputs": "railseg.inputs",
    "config": "railseg.config",
}


def graph_inputs(cfg: NetConfig) -> list[str]:
    """Input names of the exported graph: ``feats`` and the tables of this config."""
    return ["feats", *input_names(len(cfg.voxel_sizes), conv_scales(cfg))]


def model_metadata(cfg: NetConfig) -> dict[str, str]:
    """The standard ``metadata_props`` of a model with config ``cfg``."""
    return {
        META_KEYS["format"]: FORMAT_VERSION,
        META_KEYS["preset"]: cfg.preset,
        META_KEYS["classes"]: json.dumps([c.name for c in CLASSES]),
        META_KEYS["codes"]: json.dumps([c.las_code for c in CLASSES]),
        META_KEYS["voxels"]: json.dumps(list(cfg.voxel_sizes)),
        META_KEYS["features"]: json.dumps(list(FEATURES)),
        META_KEYS["inputs"]: json.dumps(graph_inputs(cfg)),
        META_KEYS["config"]: cfg.model_dump_json(),
    }
