"""The ``classical`` section of railseg's Settings: the variant, the seed and the stages' sections.

Each stage's section lives beside its stage (``RailsConfig`` in rails_config.py, read by rails.py
and tracker.py; ``ContactConfig`` in contact.py, ``CatenaryConfig`` in catenary.py,
``MastConfig`` in masts.py, ``PoleConfig`` in poles.py, ``SeedConfig`` in seed.py);
:class:`ClassicalConfig` only composes them, and each stage reads its own section.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from railseg.classical.catenary import CatenaryConfig
from railseg.classical.contact import ContactConfig
from railseg.classical.masts import MastConfig
from railseg.classical.poles import PoleConfig
from railseg.classical.rails_config import RailsConfig
from railseg.classical.seed import SeedConfig
from railseg.section import Section


class ClassicalConfig(Section):
    variant: Literal["robust", "seed"] = Field("robust", description="robust pipeline or seed 000")
    seed: int = Field(0, description="random seed of every RANSAC step")
    rails: RailsConfig = RailsConfig()
    seed_method: SeedConfig = SeedConfig()
    contact: ContactConfig = ContactConfig()
    catenary: CatenaryConfig = CatenaryConfig()
    mast: MastConfig = MastConfig()
    poles: PoleConfig = PoleConfig()
