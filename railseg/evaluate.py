"""Scoring predictions against truth: file pairing that cannot be fooled, IoU, tables.

Pairing rule: a prediction matches the truth file with the same stem after stripping one
``_input``, ``_pred`` or ``_prediction`` suffix (``tile_000_input.laz`` ↔ ``tile_000.laz``);
the extension (.las/.laz/.copc.laz) does not matter. In a truth folder, files with such a
suffix are inputs, not truth. Refused, with one line: a prediction without truth or a truth
without prediction (unless ``allow_missing``), two files of one folder with the same key, a
different point count, and points in another order (checked on the coordinates).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railseg import classes
from railseg.errors import InputError
from railseg.io.atomic import atomic_path, check_not_same, check_output_path
from railseg.io.las_read import DEFAULT_CHUNK, open_chunks
from railseg.io.paths import list_tiles, tile_stem
from railseg.metrics import REPORTED, jaccard, new_metric

if TYPE_CHECKING:
    import laspy
    from rich.table import Table

_SUFFIX = re.compile(r"_(input|pred|prediction)$")
_SHOWN = 5  # names listed in a one-line error before "..."


def tile_key(path: Path) -> str:
    """The name a prediction and its truth share (``tile_000_input.laz`` → ``tile_000``)."""
    return _SUFFIX.sub("", tile_stem(path))


@dataclass
class Pairing:
    """(prediction, truth) pairs, and the tiles on either side left without a partner."""

    pairs: list[tuple[Path, Path]] = field(default_factory=list)
    no_truth: list[Path] = field(default_factory=list)
    no_prediction: list[Path] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)


@dataclass
class Evaluation:
    """Per-tile and pooled IoU (K,) over the class map; NaN where a class is absent."""

    tiles: list[tuple[str, np.ndarray]] = field(default_factory=list)
    pooled: np.ndarray | None = None
    no_truth: list[Path] = field(default_factory=list)
    no_prediction: list[Path] = field(default_factory=list)
    #: folder entries that were not taken (sub-folders, broken links, unreadable tiles)
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    points: int = 0

    @property
    def missing(self) -> int:
        """Tiles not scored because their partner is missing."""
        return len(self.no_truth) + len(self.no_prediction)


def _names(paths: list[Path]) -> str:
    shown = ", ".join(p.name for p in paths[:_SHOWN])
    return shown + (f", ... ({len(paths)} in all)" if len(paths) > _SHOWN else "")


def _keyed(folder: Path, tiles: list[Path]) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for t in tiles:
        key = tile_key(t)
        if key in out:
            raise InputError(
                folder, f"{out[key].name} and {t.name} are both tile {key}; keep one of them"
            )
        out[key] = t
    return out


def pair_tiles(pred: Path | str, truth: Path | str, allow_missing: bool = False) -> Pairing:
    """Pair two files, or the tiles of two folders by :func:`tile_key`."""
    pred, truth = Path(pred), Path(truth)
    for p in (pred, truth):
        if not p.exists():
            raise InputError(p, "no such file or directory")
    if pred.is_file() and truth.is_file():
        return Pairing(pairs=[(pred, truth)])
    if pred.is_dir() != truth.is_dir():
        raise InputError(pred, "PRED and TRUTH must both be files or both be directories")
    p_list, t_list = list_tiles(pred), list_tiles(truth)
    if not p_list.tiles:
        raise InputError(pred, "directory holds no .las/.laz files")
    preds = _keyed(pred, p_list.tiles)
    truths = _keyed(truth, [t for t in t_list.tiles if not _SUFFIX.search(tile_stem(t))])
    out = Pairing(skipped=p_list.skipped + t_list.skipped)
    out.pairs = [(p, truths[k]) for k, p in sorted(preds.items()) if k in truths]
    out.no_truth = [p for k, p in sorted(preds.items()) if k not in truths]
    out.no_prediction = [t for k, t in sorted(truths.items()) if k not in preds]
    if not allow_missing and (out.no_truth or out.no_prediction):
        parts = []
        if out.no_truth:
            parts.append(f"{len(out.no_truth)} prediction(s) without truth in {truth}: ")
            parts[-1] += _names(out.no_truth)
        if out.no_prediction:
            parts.append(f"{len(out.no_prediction)} truth tile(s) without prediction: ")
            parts[-1] += _names(out.no_prediction)
        where = pred if out.no_truth else truth
        raise InputError(where, "; ".join(parts) + " (--allow-missing scores the rest)")
    if not out.pairs:
        raise InputError(pred, f"no prediction matches a truth file in {truth}")
    return out


def pair_files(pred: Path | str, truth: Path | str) -> list[tuple[Path, Path]]:
    """(prediction, truth) pairs of two files or two folders; every tile must have a partner."""
    return pair_tiles(pred, truth).pairs


def _aligned(a: Iterator, b: Iterator) -> Iterator[tuple]:
    """Equal-length slices of two chunk streams of the same total length."""
    ra = rb = None
    while True:
        if ra is None or len(ra) == 0:
            ra = next(a, None)
        if rb is None or len(rb) == 0:
            rb = next(b, None)
        if ra is None or rb is None:
            return
        m = min(len(ra), len(rb))
        yield ra[:m], rb[:m]
        ra, rb = ra[m:], rb[m:]


def _xyz(rec: np.ndarray, header: laspy.LasHeader) -> np.ndarray:
    scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
    return np.column_stack([rec[k] * scales[i] + offsets[i] for i, k in enumerate("XYZ")])


def read_pair(
    pred: Path, truth: Path, chunk_size: int = DEFAULT_CHUNK
) -> tuple[np.ndarray, np.ndarray]:
    """The codes (uint8) of a prediction and its truth, after checking chunk by chunk that
    they hold the same points in the same order (no coordinates kept)."""
    with open_chunks(pred, chunk_size) as (ph, pc), open_chunks(truth, chunk_size) as (th, tc):
        n = ph.point_count
        if n != th.point_count:
            raise InputError(pred, f"{n} points but truth {truth} has {th.point_count}")
        p_codes, t_codes = np.empty(n, np.uint8), np.empty(n, np.uint8)
        ps, ts = np.asarray(ph.scales), np.asarray(th.scales)
        same_grid = np.array_equal(ps, ts) and np.array_equal(ph.offsets, th.offsets)
        tol = np.maximum(1e-3, (ps + ts) / 2)
        i = 0
        for ca, cb in _aligned(pc, tc):
            a, b = ca.array, cb.array
            if same_grid:
                bad = (a["X"] != b["X"]) | (a["Y"] != b["Y"]) | (a["Z"] != b["Z"])
            else:
                bad = np.any(np.abs(_xyz(a, ph) - _xyz(b, th)) > tol, axis=1)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                at = np.round(_xyz(a[k : k + 1], ph)[0], 3).tolist()
                want = np.round(_xyz(b[k : k + 1], th)[0], 3).tolist()
                raise InputError(
                    pred,
                    f"point {i + k} is at {at} but in truth {truth} at {want}: the points are "
                    "in another order or moved (a prediction keeps the input's points in order)",
                )
            p_codes[i : i + len(a)] = ca.classification
            t_codes[i : i + len(a)] = cb.classification
            i += len(a)
    return p_codes, t_codes


def evaluate_pairs(
    pairs: list[tuple[Path, Path]] | Pairing, chunk_size: int = DEFAULT_CHUNK
) -> Evaluation:
    """IoU per tile and pooled over all points of all tiles (truth code 0 ignored)."""
    pairing = pairs if isinstance(pairs, Pairing) else Pairing(pairs=list(pairs))
    pooled = new_metric()
    out = Evaluation(
        no_truth=pairing.no_truth, no_prediction=pairing.no_prediction, skipped=pairing.skipped
    )
    for pred, truth in pairing.pairs:
        pc, tc = read_pair(pred, truth, chunk_size)
        iou = jaccard(
            classes.codes_to_indices(pc), classes.codes_to_indices(tc, truth=True), pooled
        )
        out.tiles.append((tile_key(pred), iou))
        out.points += len(pc)
    out.pooled = pooled.compute().numpy().astype(float)
    return out


def report(
    pred: Path | str,
    truth: Path | str,
    markdown: Path | str | None = None,
    allow_missing: bool = False,
    chunk_size: int = DEFAULT_CHUNK,
) -> Evaluation:
    """What ``railseg evaluate`` runs: pair, check, score, and write the markdown atomically.

    The markdown target is checked before any file is read (a missing folder is one
    :class:`~railseg.errors.OutputError` line).
    """
    pred, truth = Path(pred), Path(truth)
    if markdown is not None:
        markdown = check_output_path(markdown)
        for src in (pred, truth):
            check_not_same(src, markdown)
    ev = evaluate_pairs(pair_tiles(pred, truth, allow_missing), chunk_size)
    if markdown is not None:
        text = to_markdown(ev, f"IoU: {pred} vs {truth}")
        with atomic_path(markdown) as tmp:
            tmp.write_text(text, encoding="utf-8")
    return ev


def _fmt(v: float) -> str:
    return "-" if np.isnan(v) else f"{v:.3f}"


def missing_note(ev: Evaluation) -> str:
    """One sentence on the tiles not scored, or ""."""
    if not ev.missing:
        return ""
    return (
        f"Not scored: {len(ev.no_truth)} prediction(s) without truth, "
        f"{len(ev.no_prediction)} truth tile(s) without prediction."
    )


def to_markdown(ev: Evaluation, title: str = "") -> str:
    """The evaluation as a markdown table (reported classes, per tile and pooled)."""
    head = "| tile | " + " | ".join(classes.NAMES[k] for k in REPORTED) + " |"
    rows = [head, "|" + "---|" * (len(REPORTED) + 1)]
    for name, iou in ev.tiles:
        rows.append(f"| {name} | " + " | ".join(_fmt(iou[k]) for k in REPORTED) + " |")
    rows.append("| **pooled** | " + " | ".join(_fmt(ev.pooled[k]) for k in REPORTED) + " |")
    note = missing_note(ev)
    return (
        (f"{title}\n\n" if title else "") + "\n".join(rows) + "\n" + (f"\n{note}\n" if note else "")
    )


def render_table(ev: Evaluation, title: str = "") -> Table:
    """The evaluation as a rich Table (per tile and pooled); the caption names unscored tiles."""
    from rich.table import Table

    table = Table(title=title or None, caption=missing_note(ev) or None)
    table.add_column("tile")
    for k in REPORTED:
        table.add_column(classes.NAMES[k], justify="right")
    for name, iou in ev.tiles:
        table.add_row(name, *(_fmt(iou[k]) for k in REPORTED))
    table.add_row("[bold]pooled[/bold]", *(_fmt(ev.pooled[k]) for k in REPORTED))
    return table
