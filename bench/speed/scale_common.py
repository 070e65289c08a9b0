"""Helpers shared by ``bench.speed.scale`` and its parts: synthetic tile folders (a 2 x 2 grid of
500 m tiles mirrored from one), timed runs, the breakdown of one buffered tile, and the
catalogue part (10,000 tiles, headers only)."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np


def gen_tiles(folder: Path, tiles: int, size: float, seed: int, density: float | None) -> Path:
    """Synthetic tiles in ``folder`` (kept when complete) and a folder of their inputs only."""
    from synthetic.als import generate_tiles

    if not (folder / f"tile_{tiles - 1:03d}_input.laz").is_file():
        generate_tiles(folder, tiles, seed, size=size, density=density, overwrite=True)
    inputs = folder.with_name(folder.name + "_inputs")
    if len(list(inputs.glob("*.laz"))) != tiles:
        shutil.rmtree(inputs, ignore_errors=True)
        inputs.mkdir()
        for k in range(tiles):
            os.link(folder / f"tile_{k:03d}_input.laz", inputs / f"tile_{k:03d}.laz")
    return inputs


def mirror_grid(folder: Path, seed: int, size: float = 500.0, density: float = 30.0) -> Path:
    """A 2 x 2 grid of ``size`` m tiles made from one synthetic tile (every dimension kept):
    tile (i, j) is the tile mirrored across x when i is odd and across y when j is odd, so
    ground, tracks, wires and masts run on across every edge (a track crossing an edge at an
    angle turns there). The generator makes at most 500 m scenes; this is the grid of survey
    tiles of that size it can give."""
    import json

    import laspy

    src = gen_tiles(folder, 1, size, seed, density) / "tile_000.laz"
    grid = folder.with_name(folder.name + "_grid")
    if (grid / "m11.laz").is_file():
        return grid
    meta = json.loads((folder / "tile_000.json").read_text())
    las = laspy.read(src)
    h, raw = las.header, (np.array(las.X), np.array(las.Y))
    grid.mkdir(exist_ok=True)
    for i in (0, 1):
        for j in (0, 1):
            for k, (name, flip) in enumerate((("X", i), ("Y", j))):
                lo = round((meta["origin"][k] - h.offsets[k]) / h.scales[k])  # integer units
                edge = 2 * lo + round(2 * size / h.scales[k])  # mirrored: lo + size - (v - lo)
                setattr(las, name, edge - raw[k] if flip else raw[k])
            las.write(grid / f"m{i}{j}.laz")  # header bounds updated from the points
    return grid


def timed(inp: Path, out: Path, **kw: object) -> tuple[float, object]:
    """Wall seconds of ``railseg segment inp out`` in this process (fresh output folder)."""
    from railseg.survey.run import run_cli

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    report = run_cli(inp, out, progress=False, **kw)
    return time.perf_counter() - t0, report


def cpu_seconds() -> float:
    """CPU seconds of this process and its children so far, the workers of the process pool
    included (they are children of the fork server, which reaps them)."""
    from multiprocessing import forkserver

    t = os.times()
    cpu = t.user + t.system + t.children_user + t.children_system
    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rpartition(")")[2].split()
        cpu += sum(int(v) for v in fields[11:15]) / os.sysconf("SC_CLK_TCK")  # its own, reaped
    return cpu


def _pin(cores: set[int]) -> None:
    """Every thread of this process (BLAS and LAZ codec pools included) on ``cores``; threads
    started later inherit it from the thread that starts them."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), cores)
        except OSError:
            pass  # a thread that ended meanwhile


def timed_cpu(inp: Path, out: Path, one_core: bool = False, **kw: object) -> dict:
    """Wall and CPU seconds (driver and workers) of ``railseg segment inp out`` in this
    process; ``one_core``: pinned to one CPU (threads included) for the run."""
    cores = os.sched_getaffinity(0)
    if one_core:
        _pin({min(cores)})
    try:
        c0 = cpu_seconds()
        wall, report = timed(inp, out, **kw)
        cpu = cpu_seconds() - c0
    finally:
        _pin(cores)
    return {
        "wall": wall,
        "in_run": report.seconds,
        "cpu": cpu,
        "points": report.points,
        "load": round(os.getloadavg()[0], 2),
    }


def context_ratio(folder: Path, buffer: float) -> float:
    """(own + neighbours' points within ``buffer``) / own points, over a folder's tiles."""
    from railseg.io.buffer import read_buffer
    from railseg.survey.batch import tile_infos
    from railseg.survey.neighbours import neighbour_table

    infos = tile_infos(sorted(folder.glob("*.laz")))
    near = neighbour_table(infos, buffer)
    own = sum(t.points for t in infos)
    ctx = sum(len(read_buffer(list(near[t.path]), t.mins, t.maxs, buffer)[1]) for t in infos)
    return (own + ctx) / own


def breakdown(src: Path, buffer: float, reps: int = 3) -> dict:
    """Seconds (best of ``reps``) of one tile's stages, without and with its neighbours."""
    import laspy

    import railseg.io.buffer as buf
    from railseg.config import load_settings
    from railseg.io.las import read_tile, write_prediction
    from railseg.segment_tile import classify_points
    from railseg.survey.batch import tile_infos
    from railseg.survey.neighbours import neighbour_table

    near = neighbour_table(tile_infos(sorted(src.parent.glob("*.laz"))), buffer)[src]
    settings, times, fields = load_settings(None), {}, buf.XYZC

    def clock(key: str, fn: Callable, *args: object) -> object:
        t0 = time.perf_counter()
        out = fn(*args)
        times[key] = min(times.get(key, 1e9), time.perf_counter() - t0)
        return out

    tmp = tempfile.mkdtemp()
    for _ in range(reps):
        tile = clock("read_own", read_tile, src)
        h, strips = tile.header, buf.StripCache()
        box = (list(near), h.mins, h.maxs, buffer)
        buf.XYZC = laspy.DecompressionSelection.all()  # the former reads: every field decoded
        clock("read_neighbours_all_fields", partial(buf.read_buffer, cache=None), *box)
        buf.XYZC = fields
        clock("read_neighbours", partial(buf.read_buffer, cache=None), *box)  # each decoded
        clock("read_neighbours_first", partial(buf.read_buffer, cache=strips), *box)  # kept
        xyz, codes = clock("read_neighbours_held", partial(buf.read_buffer, cache=strips), *box)
        key = buf.file_key(src, buffer)
        clock(
            "remember_own_strip",
            buf.remember,
            key,
            tile.xyz,
            tile.classification,
            h.mins,
            h.maxs,
            buf.StripCache(),
        )
        own, own_codes = tile.local_xyz(), tile.classification
        ctx = np.concatenate([own, (xyz - tile.origin).astype(np.float32)])
        both = np.concatenate([own_codes, codes])
        idx, probs = clock("classify_own", classify_points, own, own_codes, settings)
        clock(
            "classify_with_context",
            partial(classify_points, own=len(own)),
            ctx,
            both,
            settings,
        )
        clock("write", write_prediction, tile, Path(tmp) / src.name, idx, probs)
    shutil.rmtree(tmp)
    times["own_points"], times["context_points"] = len(own), len(codes)
    times["neighbours"], times["tile"] = len(near), src.name
    return times


def catalog_tiles(folder: Path, side: int = 100, size: float = 500.0) -> Path:
    """``side`` x ``side`` tiles of ``size`` m (20 points each, one CRS), made once."""
    import laspy
    import pyproj

    last = folder / f"t_{side - 1:03d}_{side - 1:03d}.laz"
    if last.is_file():
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    crs, rng = pyproj.CRS.from_epsg(28992), np.random.default_rng(5)
    for i in range(side):
        for j in range(side):
            header = laspy.LasHeader(point_format=6, version="1.4")
            header.scales, header.offsets = [0.001] * 3, [85000.0, 446000.0, 0.0]
            header.add_crs(crs)
            las = laspy.LasData(header)
            lo = np.array([85000 + i * size, 446000 + j * size, 0.0])
            xyz = lo + rng.uniform([0, 0, 0], [size, size, 10], (20, 3))
            xyz[0, :2], xyz[1, :2] = lo[:2], lo[:2] + size - 0.001  # the whole footprint
            las.x, las.y, las.z = xyz.T
            las.write(folder / f"t_{i:03d}_{j:03d}.laz")
    return folder


def part_catalog(data: Path, buffer: float = 20.0, brute_upto: int = 2500) -> dict:
    """Seconds to catalogue 10,000 tiles (headers, CRS check) and to find every tile's
    neighbours and the duplicates, against the former all-pairs search on the first
    ``brute_upto`` tiles (it grows with the square of the count)."""
    from railseg.survey.batch import duplicate_notes
    from railseg.survey.catalog import index
    from railseg.survey.neighbours import neighbour_table

    folder = catalog_tiles(data / "catalog10k")
    t0 = time.perf_counter()
    cat = index(folder)
    res: dict = {"tiles": len(cat.tiles), "index_s": time.perf_counter() - t0}
    t0 = time.perf_counter()
    table = neighbour_table(cat.tiles, buffer)
    res["neighbours_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    res["duplicates"] = len(cat.duplicates()) + len(duplicate_notes(cat.tiles))
    res["duplicates_s"] = time.perf_counter() - t0
    res["most_neighbours"] = max(len(v) for v in table.values())
    sub = cat.tiles[:brute_upto]
    for name, fn in (
        ("grid", lambda: neighbour_table(sub, buffer)),
        ("brute", lambda: _brute(sub, buffer)),
    ):
        t0 = time.perf_counter()
        out = fn()
        res[f"{name}_{len(sub)}_s"] = time.perf_counter() - t0
        res[f"{name}_table"] = out
    res["same_answer"] = res.pop("grid_table") == res.pop("brute_table")
    res["brute_n"] = len(sub)
    res["load"] = round(os.getloadavg()[0], 2)
    return res


def _brute(infos: list, buffer: float) -> dict:
    """The all-pairs neighbour search that ``railseg.survey.batch.neighbour_table`` replaced."""
    table = {}
    for a in infos:
        keep: list = []
        for b in infos:
            if b.path == a.path or not a.overlaps(b, buffer) or a.same_area(b):
                continue
            if not any(b.same_area(c) for c in keep):
                keep.append(b)
        table[a.path] = tuple(b.path for b in keep)
    return table
