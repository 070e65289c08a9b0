"""docs/api.md runs as written: its ``python`` blocks, in order, in one namespace."""

from __future__ import annotations

import re
from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", PAGE.read_text(), flags=re.S | re.M)


def test_the_page_has_the_walkthrough():
    code = "\n".join(blocks())
    for call in ("laspy.read", "railseg.segment(", ".write(", "railseg.detect_poles(",
                 "railseg.Localizer(", ".step(", "savefig", "railseg.adapt("):  # fmt: skip
        assert call in code, call


def test_the_page_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "api_walkthrough"}
    for k, code in enumerate(blocks()):
        exec(compile(code, f"{PAGE.name} block {k + 1}", "exec"), namespace)  # noqa: S102
    out = capsys.readouterr().out
    assert "measured gauge" in out and "pole " in out and "along it" in out
    assert "InputError <points>: 1 point(s) have NaN or infinite coordinates" in out
    for png in ("cross_section.png", "along_track.png"):
        assert (tmp_path / "api_walkthrough" / png).stat().st_size > 5000
