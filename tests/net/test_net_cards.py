"""The shipped models and their model cards (railseg/models/*.json) belong together."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from railseg.net.runtime import OnnxSegmenter

MODELS = Path(__file__).resolve().parents[2] / "railseg" / "models"


@pytest.mark.parametrize("preset", ["als", "scan"])
def test_card_names_the_shipped_file_and_its_figures(preset):
    card = json.loads((MODELS / f"{preset}.json").read_text())
    onnx = MODELS / card["model"]
    assert card["preset"] == preset and onnx.name == f"{preset}.onnx"
    assert hashlib.sha256(onnx.read_bytes()).hexdigest()[:16] == card["sha256_16"]
    assert OnnxSegmenter(onnx, threads=1, preset=preset).preset == preset  # metadata checked
    assert card["commands"] and card["data"] and card["training_minutes"] > 0
    assert all(0.0 <= v <= 1.0 for v in card["test_iou"].values())
