"""Run an exported segmentation network with onnxruntime, in bounded-memory blocks.

``OnnxSegmenter(path, threads=2, preset=None)`` loads the file (intra-op ``threads``, one
inter-op thread, sequential execution) and checks it before any point is seen: a file that is
missing or not ONNX, whose metadata (:mod:`railseg.net.export`) names another format
version, preset, feature order, class list or input set, or whose scores on a small probe
block (:mod:`railseg.net.probe`) are not finite or not one per class, is an
:class:`~railseg.errors.InputError` of one line saying what differs.

``predict(xyz_local, intensity=None, return_number=None, number_of_returns=None)`` computes
the features and voxel tables itself and returns (indices uint8 (N,), probs float32 (N, K)).
Inputs wider than one block are cut into ``block_m`` squares (occupied ones only), each grown
by ``overlap_m`` on every side, on ``grids`` grids each shifted by ``block_m / grids`` (the
later grids only where the first saw a railway point: :data:`RAILWAY_SEEN`); probabilities
of points seen by several blocks are averaged. Blocks of fewer than :data:`MIN_BLOCK_POINTS`
points cannot show a railway and are not run (their points, where no other block holds them,
are labelled other; :attr:`skipped` counts them). Blocks of fewer than :data:`PACK_BELOW`
points run packed, many to one onnxruntime call, each in its own crop frame with its own
cells and voxels (:mod:`railseg.net.segments`): a sparse cloud costs time by its points, not
by the area it spans. Blocks run in a fixed order, so outputs do not depend on the thread
count or the run. Zero points, non-finite coordinates, or non-finite scores of the model on
the input are an :class:`~railseg.errors.InputError`.
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort

from railseg.classes import CLASSES, NUM_CLASSES
from railseg.errors import InputError
from railseg.io.las import Tile
from railseg.net.blocks import Blocks, block_index, packs
from railseg.net.config import NetConfig, conv_scales
from railseg.net.inputs import FEATURES, crop_offset, crop_offsets, model_frame, point_features
from railseg.net.metadata import FORMAT_VERSION, META_KEYS, graph_inputs
from railseg.net.probe import check_scores, probe_feeds
from railseg.net.segments import Segments
from railseg.net.voxels import build_tables

#: blocks with fewer points run packed (a block alone costs ~10 ms of fixed overhead)
PACK_BELOW = 4096
#: points per packed onnxruntime call (about one dense block)
PACK_POINTS = 65536
#: a railway class's probability in the first block grid from which the later grids run
RAILWAY_SEEN = 0.05
#: blocks taller than this (m) run alone (the voxel keys of a pack stay small)
PACK_Z_SPAN = 1000.0
#: blocks (45 m squares grown by their overlap) with fewer points cannot show a railway (a
#: survey that resolves rail heads holds thousands of points there): they are not run, and a
#: point that no run block holds is labelled other with probability 1 (``skipped``)
MIN_BLOCK_POINTS = 32


def _session(path: Path, threads: int) -> ort.InferenceSession:
    if not path.is_file():
        raise InputError(path, "model file not found")
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own classes for every kind of bad file
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]
        raise InputError(path, f"not a loadable ONNX model ({first})") from None


def _expect(path: Path, meta: dict[str, str], key: str, want: object) -> None:
    raw = meta.get(META_KEYS[key])
    if raw is None:
        raise InputError(path, f"not a railseg model: metadata {META_KEYS[key]!r} missing")
    have = raw if isinstance(want, str) else json.loads(raw)
    if have != want:
        raise InputError(path, f"model {key} {have} differs from this railseg's {want}")


class OnnxSegmenter:
    """A checked onnxruntime session of a railseg network (module docstring)."""

    def __init__(self, path: Path | str, threads: int = 2, preset: str | None = None) -> None:
        self.path = Path(path)
        self.session = _session(self.path, threads)
        meta = dict(self.session.get_modelmeta().custom_metadata_map)
        _expect(self.path, meta, "format", FORMAT_VERSION)
        if preset is not None:
            _expect(self.path, meta, "preset", preset)
        _expect(self.path, meta, "features", list(FEATURES))
        _expect(self.path, meta, "classes", [c.name for c in CLASSES])
        _expect(self.path, meta, "codes", [c.las_code for c in CLASSES])
        try:
            self.cfg = NetConfig.model_validate_json(meta[META_KEYS["config"]])
        except Exception as exc:
            raise InputError(
                self.path, f"model config unreadable: {str(exc).splitlines()[0]}"
            ) from None
        names = graph_inputs(self.cfg)
        graph = [i.name for i in self.session.get_inputs()]
        if graph != names:
            raise InputError(self.path, f"model inputs {graph} differ from the expected {names}")
        outputs = [o.name for o in self.session.get_outputs()]
        if "logits" not in outputs:
            raise InputError(self.path, f"model outputs {outputs}; railseg reads 'logits'")
        self.metadata = meta
        self._probe()
        #: Points of the last :meth:`predict` labelled other unseen, in too sparse blocks.
        self.skipped = 0
        #: Seconds spent per stage over this object's life (``features``, ``tables``, ``onnx``).
        self.timings = {"features": 0.0, "tables": 0.0, "onnx": 0.0}

    def _probe(self) -> None:
        """Run the probe block once; refuse scores that are not finite (n, classes)."""
        feeds = probe_feeds(self.cfg)
        try:
            out = self.session.run(["logits"], feeds)[0]
        except Exception as exc:  # onnxruntime's own classes for a graph that cannot run
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]
            raise InputError(self.path, f"model fails on a probe block ({first})") from None
        check_scores(self.path, out, len(feeds["feats"]))

    @property
    def preset(self) -> str:
        """The preset the model was trained for (``als`` or ``scan``)."""
        return self.cfg.preset

    def logits(
        self, xyz_model: np.ndarray, feats: np.ndarray, segments: Segments | None = None
    ) -> np.ndarray:
        """(N, K) float32 logits of one block of model-frame points and their features (of
        packed blocks, each in its own frame, with ``segments``)."""
        feeds = {"feats": np.ascontiguousarray(feats, np.float32)}
        cfg = self.cfg
        t0 = time.perf_counter()
        tables = build_tables(
            xyz_model, cfg.voxel_sizes, cfg.max_per_voxel, conv_scales(cfg), segments
        )
        t1 = time.perf_counter()
        out = self.session.run(["logits"], feeds | tables.as_inputs())[0]
        self.timings["tables"] += t1 - t0
        self.timings["onnx"] += time.perf_counter() - t1
        return out

    def predict(
        self,
        xyz_local: np.ndarray,
        intensity: np.ndarray | None = None,
        return_number: np.ndarray | None = None,
        number_of_returns: np.ndarray | None = None,
        source: str = "input",
    ) -> tuple[np.ndarray, np.ndarray]:
        """Training indices uint8 (N,) and probabilities float32 (N, K) of local points.

        ``source`` names the input in errors (zero points, non-finite coordinates or scores).
        """
        xyz = np.asarray(xyz_local)
        if xyz.ndim != 2 or xyz.shape[1] < 3:
            raise InputError(source, f"points must be (N, 3), got shape {xyz.shape}")
        xyz = xyz[:, :3]
        n = len(xyz)
        if n == 0:
            raise InputError(source, "zero points; nothing to segment")
        if not np.isfinite(xyz).all():
            raise InputError(source, "non-finite coordinates (NaN or infinity)")
        extras = [
            None if a is None else np.asarray(a)
            for a in (intensity, return_number, number_of_returns)
        ]
        for a in extras:
            if a is not None and len(a) != n:
                raise InputError(source, f"an attribute has {len(a)} values for {n} points")
        xyz = model_frame(xyz, self.cfg.preset, self.cfg.frame)
        cfg = self.cfg
        shifts = [g * cfg.block_m / cfg.grids for g in range(cfg.grids)]
        # every grid's index before the (N, K) sums: their temporaries never add up
        grids = [block_index(xyz, cfg.block_m, cfg.overlap_m, shift) for shift in shifts]
        self.skipped = 0
        if len(grids[0]) == 1:  # a scan or a small tile: no copies, no accumulation
            probs = self._run(xyz, extras, None)
        else:
            probs = np.zeros((n, NUM_CLASSES), np.float32)
            seen = np.zeros(n, np.float32)
            self._add_blocks(xyz, extras, grids[0], probs, seen)
            # later grids only where the first saw a railway: a field far off costs one run
            railway = probs[:, 1:].max(axis=1) >= RAILWAY_SEEN * seen if cfg.grids > 1 else None
            for blocks in grids[1:]:
                self._add_blocks(xyz, extras, blocks, probs, seen, railway)
            alone = seen == 0  # only in blocks too sparse to show a railway
            self.skipped = int(alone.sum())
            probs[alone, 0], seen[alone] = 1.0, 1.0
            probs /= seen[:, None]
        if not np.isfinite(probs).all():
            raise InputError(
                source, f"model {self.path} gives non-finite scores (NaN or infinity) here"
            )
        return probs.argmax(axis=1).astype(np.uint8), probs

    def _add_blocks(
        self,
        xyz: np.ndarray,
        extras: list,
        blocks: Blocks,
        probs: np.ndarray,
        seen: np.ndarray,
        only: np.ndarray | None = None,
    ) -> None:
        """Add the probabilities of every block big enough to run (and, with ``only``,
        holding a point it marks) to ``probs``, and the number of such blocks holding each
        point to ``seen``."""
        run = blocks.sizes >= MIN_BLOCK_POINTS
        if only is not None:
            run &= np.maximum.reduceat(only[blocks.index], blocks.starts[:-1])
        seen += np.bincount(blocks.gather(np.flatnonzero(run)), minlength=len(seen))
        packed = self._packable(xyz, blocks) & run
        for b in np.flatnonzero(~packed & run):
            idx = blocks[b]
            probs[idx] += self._run(xyz, extras, idx)
        for idx, sizes in packs(blocks, np.flatnonzero(packed), PACK_POINTS):
            np.add.at(probs, idx, self._run(xyz, extras, idx, sizes))

    def _run(
        self, xyz: np.ndarray, extras: list, idx: np.ndarray | None, sizes: np.ndarray | None = None
    ) -> np.ndarray:
        """Probabilities (M, K) of the points ``idx`` (None: all) of ``xyz``: one block, or
        with ``sizes`` blocks packed one after another, each in its own crop frame."""
        seg = None if sizes is None else Segments.of_sizes(sizes)
        p = (xyz if idx is None else xyz[idx]).astype(np.float64)
        preset = self.cfg.preset
        off = crop_offset(p, preset) if seg is None else crop_offsets(p, preset, seg)[seg.gid]
        local = (p - off).astype(np.float32)
        t0 = time.perf_counter()
        attrs = [a if a is None or idx is None else a[idx] for a in extras]
        feats = point_features(
            local, *attrs, self.cfg.intensity, segments=seg, returns=self.cfg.returns
        )
        self.timings["features"] += time.perf_counter() - t0
        return softmax(self.logits(local, feats, seg))

    def _packable(self, xyz: np.ndarray, blocks: Blocks) -> np.ndarray:
        """(B,) bool: the blocks that run packed (few points, not too tall)."""
        z = np.asarray(xyz[blocks.index, 2], np.float64)
        first = blocks.starts[:-1]
        tall = np.maximum.reduceat(z, first) - np.minimum.reduceat(z, first) > PACK_Z_SPAN
        return (blocks.sizes < PACK_BELOW) & ~tall

    def predict_tile(self, tile: Tile) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`predict` on a tile read by :func:`railseg.io.las.read_tile` (with records):
        local coordinates, intensity and return numbers where the file has them."""
        attrs = tile_attributes(tile)
        return self.predict(tile.local_xyz(), **attrs, source=str(tile.path))


@functools.lru_cache(maxsize=4)
def _loaded(path: Path, identity: tuple[int, ...], threads: int, preset: str) -> OnnxSegmenter:
    return OnnxSegmenter(path, threads=threads, preset=preset)


def loaded(path: Path | str, threads: int, preset: str) -> OnnxSegmenter:
    """The checked model at ``path``, loaded once per process, file, thread count and preset
    (a file replaced at the same path is loaded afresh; a missing one is the runtime's error).

    Example::

        net = loaded("railseg/models/scan.onnx", 2, "scan")
    """
    path = Path(path)
    try:
        st = path.stat()
    except OSError:
        return OnnxSegmenter(path, threads=threads, preset=preset)
    return _loaded(path, (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns), threads, preset)


def tile_attributes(tile: Tile) -> dict[str, np.ndarray | None]:
    """``intensity``, ``return_number`` and ``number_of_returns`` of a tile's records
    (None for each one missing, or when the tile was read without records)."""
    out: dict[str, np.ndarray | None] = dict.fromkeys(_ATTRS)
    if not tile.records:
        return out
    names = set(tile.records[0].point_format.dimension_names)
    for name in _ATTRS:
        if name in names:
            out[name] = np.concatenate([np.asarray(r[name]) for r in tile.records])
    return out


_ATTRS = ("intensity", "return_number", "number_of_returns")


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax in float32 (max subtracted first)."""
    z = logits - logits.max(axis=1, keepdims=True)
    np.exp(z, out=z)
    z /= z.sum(axis=1, keepdims=True)
    return z.astype(np.float32, copy=False)
