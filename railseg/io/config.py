"""The ``io`` settings section: how tiles are streamed and what a prediction file holds."""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class IOConfig(Section):
    chunk_size: int = Field(1_000_000, gt=0, description="points per chunk when streaming")
    write_probabilities: bool = Field(True, description="write prob_<class> and entropy dims")
