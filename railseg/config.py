"""One typed configuration: defaults in code, YAML under configs/ overrides them.

Each section is a pydantic model; :class:`Settings` nests them. ``railseg dump-config`` writes
the effective settings back as YAML.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import Field, ValidationError

from railseg.classical.config import ClassicalConfig
from railseg.errors import InputError, os_problem
from railseg.localization.config import LocalizationConfig
from railseg.pole_verify import ScanPolesConfig
from railseg.section import Section


class IOConfig(Section):
    chunk_size: int = Field(1_000_000, gt=0, description="points per chunk when streaming")
    write_probabilities: bool = Field(True, description="write prob_<class> and entropy dims")


class RunConfig(Section):
    # 20 m, where the issue put it. Against --buffer 0 (bench.speed.scale, bench/results/scale.md):
    # 1.12x wall serially and 1.21x in a one-thread worker on 500 m tiles, 1.44x on 100 m
    # sub-tiles (with the neighbours' 20 m they classify 1.47x the points); 10 m kept the edges
    # as well (seeds 2050 and 2040) at 1.26x on those sub-tiles
    buffer: float = Field(
        20.0, ge=0, le=500, description="m of neighbouring tiles read around a tile (0: off)"
    )


class NetRunConfig(Section):
    model: Path | None = Field(
        None,
        description="ONNX model of --method net (default: the shipped railseg/models/als.onnx)",
    )
    threads: int | None = Field(
        None,
        ge=1,
        le=256,
        description="onnxruntime intra-op threads per process, in every command (unset: the "
        "cores available, shared among the workers: railseg/threads.py)",
    )


class Settings(Section):
    io: IOConfig = IOConfig()
    run: RunConfig = RunConfig()
    net: NetRunConfig = NetRunConfig()
    classical: ClassicalConfig = ClassicalConfig()
    localization: LocalizationConfig = LocalizationConfig()
    scans: ScanPolesConfig = ScanPolesConfig()


def load_yaml(path: Path | str | None) -> dict:
    """Read a YAML mapping, with one-line errors."""
    if path is None:
        return {}
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "config file not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise InputError(path, f"invalid YAML ({str(exc).splitlines()[0]})") from None
    except UnicodeDecodeError:
        raise InputError(path, "config is not a UTF-8 text (YAML) file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read the config ({os_problem(exc)})") from None
    if not isinstance(data, dict):
        raise InputError(path, "config must be a YAML mapping")
    return data


def load_settings(path: Path | str | None = None, model: type[Section] = Settings) -> Section:
    """Defaults, overridden by the YAML file at ``path`` (if any)."""
    data = load_yaml(path)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise InputError(path, f"config error at {where}: {first['msg']}") from None


def dump_settings(settings: Section) -> str:
    """The settings as YAML text."""
    return yaml.safe_dump(settings.model_dump(mode="json"), sort_keys=False)
