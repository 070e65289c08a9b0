"""``railseg.adapt_scans``: the scan network fine-tuned on a trip's own scans (``adapt-scans``).

Everything is checked before the first scan is labelled: the trip (scans, times, frame, GNSS
fixes: :func:`railseg.localization.trip_io.read_trip`), its map (it must exist and hold
``power=catenary_mast`` nodes, else no teacher can be built), ``base`` (a scan model), and the
output (its folder exists and is writable; it is not in the trip nor the base model). The
work is :func:`railseg.api.adapt_scans_run.adapt_scans`'s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from railseg.api.adapt import check_output
from railseg.api.adapt_scans_run import ScanCard
from railseg.api.poles import SCAN_MODEL
from railseg.config import Settings, as_settings
from railseg.errors import InputError
from railseg.scans.pole_verify import MODEL as SHIPPED_VERIFIER
from railseg.scans.pole_verify import beside, verifier_for


def check_scan_base(path: Path) -> None:
    """``base`` must be a scan model of this railseg (an :class:`InputError` otherwise).

    Example::

        check_scan_base(Path("railseg/models/scan.onnx"))
    """
    from railseg.net.runtime import OnnxSegmenter

    if not path.is_file():
        raise InputError(path, "model file not found (--base)")
    seg = OnnxSegmenter(path, threads=1)
    if seg.preset != "scan":
        raise InputError(path, f"a {seg.preset} model, not a scan model (--base)")


def adapt_scans(
    trip: str | Path,
    out: str | Path,
    minutes: float = 15.0,
    seed: int = 0,
    base: str | Path | None = None,
    rounds: int = 1,
    steps: int | None = None,
    max_scans: int = 400,
    radius_m: float = 4.0,
    config: Settings | str | Path | Mapping[str, Any] | None = None,
    progress: Callable[[str, float], None] | None = None,
) -> ScanCard:
    """Fine-tune the scan network on a trip's own scans, taught by its map; returns its card.

    ``trip`` is a trip folder (``velodyne/*.bin``, ``times.txt``, ``gnss.csv``, ``frame.json``,
    ``map.osm`` with ``power=catenary_mast`` nodes); its ``labels/`` and ``poses.txt`` are
    never read. ``out`` is the ONNX model to write; its card goes beside it as ``OUT.json`` and
    its refitted pole verifier as ``OUT.verify.json`` (``segment-scans --model OUT`` uses it
    unless ``scans.verifier`` names another). Pole candidates of the classical detector and
    of ``base`` (default: the shipped scan model) are placed by the GNSS fixes (``rounds`` 2:
    then again by a replay with the first round's model) and judged by the mapped masts within
    ``radius_m``; ``base`` is fine-tuned on up to ``max_scans`` scans for ``minutes`` (or
    ``steps`` per round: the same seed and steps give the same weights). ``config``: the
    settings (``net.threads``); ``progress`` is called with (what, fraction done). Bad input
    raises :class:`~railseg.errors.RailsegError` before any scan is labelled.

    Example::

        card = railseg.adapt_scans("trip/", "trip.onnx", minutes=10)
        print(card.candidates[0]["positive"], card.verifier["refitted"])
    """
    import torch

    from railseg.api.adapt_scans_run import ScanAdaptOptions
    from railseg.api.adapt_scans_run import adapt_scans as run
    from railseg.localization.railmap import RailMap
    from railseg.localization.trip_io import read_trip
    from railseg.scans.adapt_teacher import TeacherConfig
    from railseg.threads import onnx_threads

    trip, out = Path(trip), Path(out)
    if not trip.is_dir():
        raise InputError(trip, "trip folder not found")
    if not (trip / "map.osm").is_file():
        raise InputError(trip / "map.osm", "no map: cannot build a teacher (no model written)")
    if not (trip / "gnss.csv").is_file():
        raise InputError(trip / "gnss.csv", "no GNSS fixes: cannot place the scans on the map")
    if not 1 <= rounds <= 2:
        raise InputError(rounds, "--rounds must be 1 (GNSS) or 2 (then a replay)")
    base_path = Path(base) if base is not None else SCAN_MODEL
    check_scan_base(base_path)
    check_output(out, [trip, base_path])
    for extra in (out.with_suffix(".json"), beside(out)):
        check_output(extra, [trip, base_path])
    trip_data = read_trip(trip)
    settings = as_settings(config)
    rmap = RailMap.for_trip(trip, cfg=settings.localization.railmap)
    if not len(rmap.poles):
        raise InputError(
            trip_data.map_path,
            "the map holds no power=catenary_mast node: cannot build a teacher (no model written)",
        )
    opts = ScanAdaptOptions(
        minutes=minutes,
        seed=seed,
        rounds=rounds,
        steps=steps,
        base=base_path,
        base_verifier=verifier_for(base_path, settings.scans.verifier) or SHIPPED_VERIFIER,
        max_scans=max_scans,
        teacher=TeacherConfig(radius_m=radius_m),
    )
    opts.threads = onnx_threads(settings.net.threads)
    torch.set_num_threads(opts.threads)
    return run(trip_data, rmap, out, opts, progress)
