"""Segment one tile: read it once, classify it (with its neighbours' points as context), write.

Outputs keep the contract of ``docs/architecture.md`` (LAS 1.4, every point and dimension
kept, ``prob_<class>`` and ``entropy`` extra dims), written atomically by
:func:`railseg.io.las.write_prediction`. Runs over many tiles are in :mod:`railseg.survey.batch`,
the command line's run in :mod:`railseg.survey.run`.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railseg import classes
from railseg.classical.tracks import Track
from railseg.config import Settings
from railseg.errors import RailsegError
from railseg.io.buffer import file_key, read_buffer, remember
from railseg.io.las import Tile, read_tile
from railseg.segmentation import Segmentation, TrackLine

if TYPE_CHECKING:
    from railseg.net.runtime import OnnxSegmenter


class Method(StrEnum):
    """How tiles are segmented: the rules, the point network (ONNX), or ``auto``: the
    network, with the rules' labels for the classes the rules show it gets wrong
    (:mod:`railseg.agreement`)."""

    classical = "classical"
    net = "net"
    auto = "auto"


#: Where the trained default models ship (``railseg/models/<preset>.onnx``).
MODELS = Path(__file__).resolve().parent / "models"
#: the network's points in blocks too sparse to run are noted when they are this share of the
#: tile or more (a few stray points at a tile's corner are no news)
SPARSE_NOTE_SHARE = 0.001


class Variant(StrEnum):
    """Which classical pipeline runs."""

    robust = "robust"
    seed = "seed"


def classify_tile(
    tile: Tile,
    settings: Settings,
    method: Method | str = Method.classical,
    context: tuple[np.ndarray, np.ndarray] | None = None,
    notes: list[str] | None = None,
    checks: dict | None = None,
    tracks: list[Track] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(indices (N,) uint8, probs (N, K) float32) of a tile that has been read.

    The classical teacher runs in every method, on ``context`` (the tile's local xyz and codes
    followed by its neighbours' points) when given; the network sees the tile's intensity and
    return numbers too, and is checked against the teacher (:func:`_with_network`).
    ``tracks`` receives the teacher's tracks (local coordinates).
    """
    xyz, codes = context if context is not None else (tile.local_xyz(), tile.classification)
    found: list[Track] = []
    indices, probs = classify_points(xyz, codes, settings, own=len(tile), tracks=found)
    if tracks is not None:
        tracks.extend(found)
    if Method(method) is Method.classical:
        return indices, probs
    teacher = (indices, probs, found)
    return _with_network(tile, settings, Method(method), teacher, notes, checks)


def segment_file(
    src: Path,
    dst: Path,
    settings: Settings,
    method: Method | str = Method.classical,
    neighbours: tuple[Path, ...] = (),
    notes: list[str] | None = None,
    checks: dict | None = None,
) -> tuple[bool, int]:
    """Segment one tile into ``dst``; returns (any railway class found, points).

    The file is opened and decoded once: the :class:`Tile` carries its records to the writer.
    The classical teacher runs in every method: points of ``neighbours`` within
    ``settings.run.buffer`` m of the tile are classified with it as context, and only the
    tile's own points are written (a neighbour that cannot be read is left out, with a line in
    ``notes``). The network classifies a tile in overlapping blocks of its own; with it,
    ``checks`` receives the per-class ``agreement`` with the teacher, the classes that fell
    back to it (``fallback``, ``auto`` only) and the share of points whose label ``auto`` took
    from it (``from_rules``), and ``notes`` a line where they do not agree.
    """
    method = Method(method)
    buffered = bool(neighbours) and settings.run.buffer > 0
    key = file_key(src, settings.run.buffer) if buffered else None
    tile = read_tile(src, settings.io.chunk_size)
    if buffered:  # its neighbours, run later in this process, need its border strip
        remember(key, tile.xyz, tile.classification, tile.header.mins, tile.header.maxs)
    seg = segment_tile(tile, settings, method, neighbours, notes)
    if checks is not None and method is not Method.classical:
        checks.update(agreement=seg.agreement, fallback=seg.fallback, from_rules=seg.from_rules)
    seg.write(dst)
    return seg.found_railway, len(tile)


def segment_tile(
    tile: Tile,
    settings: Settings,
    method: Method | str = Method.classical,
    neighbours: tuple[Path, ...] = (),
    notes: list[str] | None = None,
) -> Segmentation:
    """The :class:`~railseg.segmentation.Segmentation` of a tile that has been read (what
    ``railseg segment`` writes and :func:`railseg.segment` returns): :func:`classify_tile`,
    with the points of ``neighbours`` within ``settings.run.buffer`` m as context
    (:func:`with_context`), and the teacher's tracks moved to projected coordinates.
    ``notes`` receives the warnings as well as the result's ``notes``.

    Example::

        seg = segment_tile(read_tile("tile.laz"), Settings(), "auto")
    """
    method, said, checks, found = Method(method), [], {}, []
    buffered = bool(neighbours) and settings.run.buffer > 0
    context = with_context(tile, tuple(neighbours), settings, said) if buffered else None
    indices, probs = classify_tile(tile, settings, method, context, said, checks, found)
    if notes is not None:
        notes.extend(said)
    return Segmentation(
        tile,
        indices,
        probs,
        method.value,
        [TrackLine.from_track(t, tile.origin) for t in found],
        said,
        checks.get("agreement", {}),
        checks.get("fallback", []),
        settings.io.write_probabilities,
        checks.get("from_rules"),
    )


def _with_network(
    tile: Tile,
    settings: Settings,
    method: Method,
    teacher_run: tuple[np.ndarray, np.ndarray, list[Track]],
    notes: list[str] | None,
    checks: dict | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The network's labels of a tile, checked against the teacher's (its labels,
    probabilities and tracks; ``auto``: blended)."""
    from railseg import agreement as ag
    from railseg import crosscheck as cc
    from railseg.net.columns import complete_masts
    from railseg.net.runtime import MIN_BLOCK_POINTS, tile_attributes

    teacher, teacher_probs, teacher_tracks = teacher_run

    src = tile.path
    notes = notes if notes is not None else []
    attrs = tile_attributes(tile)
    if not _any_positive(attrs["intensity"]):
        notes.append(
            f"{src}: the file has no intensities; the network reads them and "
            "finds rails poorly without (--method classical does not need them)"
        )
    net = segmenter(settings)
    xyz = tile.local_xyz()
    indices, probs = net.predict(xyz, **attrs, source=str(src))
    if method is not Method.auto:  # auto's checks count the masts the network misses
        indices = complete_masts(xyz, probs, indices, settings.net.columns)
    if net.skipped and net.skipped >= SPARSE_NOTE_SHARE * len(tile):  # a few strays: no news
        notes.append(
            f"{src}: {net.skipped:,} of {len(tile):,} points lie in "
            f"{net.cfg.block_m:g} m blocks of under {MIN_BLOCK_POINTS} points, too sparse "
            "to show a railway: labelled other without the network"
        )
    conf = settings.net.agree_confidence
    agree = ag.agreement(indices, teacher, teacher_probs, conf)
    reasons, also = cc.auto_checks(
        xyz,
        indices,
        teacher,
        teacher_probs,
        teacher_tracks,
        conf,
        settings.classical.rails,
        probs,
        settings.net.auto_min_probability,
    )
    fallback = sorted(reasons) if method is Method.auto else []
    if checks is not None:
        checks.update(agreement=agree, fallback=fallback)
    if reasons:
        what = "the teacher's labels taken" if fallback else "--method auto takes the rules' here"
        whys = "; ".join(f"{k}: {v}" for k, v in reasons.items())
        notes.append(f"{src}: network disagrees with the classical teacher ({whys}): {what}")
    elif ag.teacher_silent(teacher) and np.isin(indices, classes.RAILWAY_INDICES).any():
        notes.append(
            f"{src}: the classical teacher finds no railway here and the network does; "
            "its labels are kept unchecked"
        )
    if method is not Method.auto:
        return indices, probs
    idx, out = ag.blend(indices, probs, teacher, teacher_probs, fallback, also)
    if checks is not None:
        checks.update(from_rules=float(np.count_nonzero(idx != indices) / max(len(idx), 1)))
    return idx, out


def _any_positive(values: np.ndarray | None) -> bool:
    return values is not None and bool((np.asarray(values) > 0).any())


def model_path(settings: Settings, preset: str = "als") -> Path:
    """The ONNX model of ``--method net``: the configured one, else the shipped default."""
    from railseg.errors import InputError

    path = settings.net.model or MODELS / f"{preset}.onnx"
    if not Path(path).is_file():
        why = "model file not found" if settings.net.model else "no shipped model; pass --model"
        raise InputError(path, why)
    return Path(path)


def segmenter(settings: Settings, preset: str = "als") -> OnnxSegmenter:
    """The loaded (and checked) network of ``settings``, one per process and model file (a
    file replaced at the same path is loaded afresh)."""
    from railseg.net.runtime import loaded
    from railseg.threads import onnx_threads

    return loaded(model_path(settings, preset), onnx_threads(settings.net.threads), preset)


def with_context(
    tile: Tile, neighbours: tuple[Path, ...], settings: Settings, notes: list[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The tile's local xyz and codes followed by its neighbours' points within
    ``settings.run.buffer`` m (a neighbour that cannot be read is left out, with a line in
    ``notes``).

    Example::

        xyz, codes = with_context(tile, (Path("east.laz"),), Settings())
    """
    h, ctx, ctx_codes = tile.header, [], []
    for path in neighbours:
        try:
            xyz, codes = read_buffer([path], h.mins, h.maxs, settings.run.buffer)
        except (RailsegError, OSError) as exc:
            if notes is not None:
                notes.append(f"{tile.path.name}: neighbour left out, edges run unbuffered: {exc}")
            continue
        ctx.append((xyz - tile.origin).astype(np.float32))
        ctx_codes.append(codes)
    return (
        np.concatenate([tile.local_xyz(), *ctx]),
        np.concatenate([tile.classification, *ctx_codes]),
    )


def classify_points(
    xyz: np.ndarray,
    codes: np.ndarray,
    settings: Settings,
    own: int | None = None,
    tracks: list[Track] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The classical teacher's (indices (N,) uint8, probs (N, K) float32) of local float32
    points and their codes; with ``own``, of the first ``own`` points only (the rest is
    context); ``tracks`` receives the tracks it found."""
    from railseg.classical import classify

    return classify(xyz, codes, settings.classical, own=own, tracks=tracks)
