"""The base of every config section: a pydantic model in which unknown keys are errors.

It lives apart from :mod:`railseg.config` so that section modules anywhere in the package can
use it while ``railseg.config`` imports them to build :class:`~railseg.config.Settings`.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    """A config section; typos in YAML keys fail instead of passing silently."""

    model_config = ConfigDict(extra="forbid")
