"""Where the benchmarks find the repository, keep their generated data and write results."""

from __future__ import annotations

from pathlib import Path

#: the repository root (the benchmarks run from here: ``python -m bench.GROUP.NAME``)
ROOT = Path(__file__).resolve().parents[1]
#: generated tiles, trips and predictions, cached between runs (git-ignored)
DATA = ROOT / "bench" / "data"
#: the result files that README.md and docs/ cite
RESULTS = ROOT / "bench" / "results"


def write_report(name: str, lines: list[str]) -> None:
    """Write ``lines`` to ``bench/results/NAME.md`` (one per line, a newline at the end) and
    print them."""
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
