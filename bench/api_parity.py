"""The Python API against the command line on the demo's data: the same bytes, the same labels.

    python -m bench.api_parity                 # the demo's 2 tiles of 200 m and its 3 s trip
    python -m bench.api_parity --work /tmp/parity

Makes the demo's data (``make demo``: ALS tiles of seed 7, a 3 s trip of seed 7), then
compares, file by file and scan by scan:

- ``railseg segment FOLDER OUT --method M`` with ``railseg.segment(tile, method=M,
  neighbours=the other tiles).write(...)``, for M = classical, net and auto (SHA-256 of the
  files), and the same from a ``laspy.LasData``;
- ``railseg segment-scans`` with ``railseg.detect_poles`` (every label of every scan), for
  the network and the rules;
- ``railseg replay`` with a loop over ``railseg.Localizer.step`` fed the trip's scans and
  fixes (every estimate's xy and heading against ``estimate.tum``).

Written to ``bench/results/api_parity.md``.
"""

from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

import laspy
import numpy as np

import railseg
from bench.paths import RESULTS

METHODS = ("classical", "net", "auto")


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _cli(*args: object) -> None:
    subprocess.run(
        [sys.executable, "-m", "railseg", *map(str, args)],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def make_data(work: Path) -> tuple[list[Path], Path]:
    """The demo's tiles (inputs only, in one folder) and trip."""
    from synthetic.tiles import generate_tiles
    from synthetic.trip import generate_trip

    if not (work / "als").is_dir():
        generate_tiles(work / "als", tiles=2, seed=7, size=200.0, progress=False)
    folder = work / "in"
    folder.mkdir(exist_ok=True)
    for p in sorted((work / "als").glob("*_input.laz")):
        if not (folder / p.name).exists():
            (folder / p.name).write_bytes(p.read_bytes())
    trip = work / "trip"
    if not trip.is_dir():
        generate_trip(trip, seed=7, duration=3.0, poles="many", channels=32, progress=False)
    return sorted(folder.glob("*.laz")), trip


def tiles_rows(tiles: list[Path], work: Path) -> list[str]:
    rows = []
    for method in METHODS:
        cli = work / f"cli_{method}"
        _cli("segment", tiles[0].parent, cli, "--method", method, "--no-progress")
        for t in tiles:
            others = [o for o in tiles if o != t]
            api = work / f"api_{method}_{t.name}"
            railseg.segment(t, method=method, neighbours=others).write(api)
            las = work / f"las_{method}_{t.name}"
            railseg.segment(laspy.read(t), method=method, neighbours=others).write(las)
            same = _sha(api) == _sha(cli / t.name)
            same_las = _sha(las) == _sha(cli / t.name)
            rows.append(
                f"| `segment --method {method}` | {t.name} | "
                f"{'identical' if same else 'DIFFERENT'} | "
                f"{'identical' if same_las else 'DIFFERENT'} |"
            )
    return rows


def scans_rows(trip: Path, work: Path) -> list[str]:
    rows = []
    scans = sorted((trip / "velodyne").glob("*.bin"))
    for method in ("net", "classical"):
        out = work / f"labels_{method}"
        _cli("segment-scans", trip, out, "--method", method)
        same = poles = 0
        for s in scans:
            found = railseg.detect_poles(np.fromfile(s, np.float32).reshape(-1, 4), method)
            same += np.array_equal(found.labels, np.fromfile(out / f"{s.stem}.label", np.uint32))
            poles += len(found)
        rows.append(
            f"| `segment-scans --method {method}` | {len(scans)} scans | "
            f"{same} of {len(scans)} identical ({poles} landmark poles) | |"
        )
    return rows


def replay_rows(trip: Path, work: Path) -> list[str]:
    """The replay's estimates against a loop over Localizer.step given what the replay knows
    beforehand: the trip's period and start speed, and its sensor's sweep."""
    from railseg.localization.config import LocalizationConfig
    from railseg.localization.filterloop import due_fixes, trip_priors
    from railseg.localization.sweep import choose_sweep
    from railseg.localization.trajectory import write_tum
    from railseg.localization.trip_io import read_trip

    _cli("replay", trip, "--out", work / "replay", "--no-progress")
    cli = np.loadtxt(work / "replay" / "estimate.tum")
    tr, cfg = read_trip(trip), LocalizationConfig()
    g = tr.gnss
    good = g.std <= cfg.measure.gnss_max_std_m
    period, speed = trip_priors(tr.times, g.t[good], g.xy[good])
    sw = choose_sweep(None, None, trip, (tr.scan(k) for k in range(3)))
    update = {"sweep_start_deg": sw.start_deg, "sweep_deg": sw.sweep_deg, "deskew": sw.deskew}
    odo = cfg.odometry.model_copy(update=update)
    cfg = cfg.model_copy(update={"odometry": odo})
    fixes = np.column_stack([g.t, g.xy, g.std, g.z])
    due, sent, got = due_fixes(tr.times, g.t, good), 0, []
    with railseg.Localizer(
        tr.map_path, cfg, frame=tr.frame, period=period, start_speed=speed
    ) as loc:
        for k, t in enumerate(tr.times):
            est = loc.step(tr.scan(k), t, gnss=fixes[sent : due[k]] if due[k] > sent else None)
            sent = due[k]
            got.append([est.xy[0], est.xy[1], est.heading])
    got = np.asarray(got)
    mine = work / "api_estimate.tum"  # the API's xy and heading, the replay's altitude
    write_tum(mine, tr.times, np.column_stack([got[:, :2], cli[:, 3]]), got[:, 2])
    same = mine.read_bytes() == (work / "replay" / "estimate.tum").read_bytes()
    err = np.abs(got[:, :2] - cli[:, 1:3]).max()
    said = "identical" if same else "DIFFERENT"
    return [
        f"| `replay` | {len(tr.times)} scans | estimate.tum (x, y, heading) {said}; "
        f"largest xy difference {err:.1e} m | |"
    ]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=RESULTS / "api_parity.md")
    a = ap.parse_args(argv)
    work = a.work or Path(tempfile.mkdtemp(prefix="railseg-parity-"))
    work.mkdir(parents=True, exist_ok=True)
    tiles, trip = make_data(work)
    rows = [*tiles_rows(tiles, work), *scans_rows(trip, work), *replay_rows(trip, work)]
    text = "\n".join(
        [
            "# The Python API against the command line (the demo's data)",
            "",
            "`python -m bench.api_parity` (bench/api_parity.py): the demo's 2 tiles of 200 m "
            "(seed 7) and 3 s trip (seed 7). Tiles: SHA-256 of the file `railseg segment` "
            "writes for the folder against `railseg.segment(path or laspy.LasData, "
            "neighbours=the other tile).write()`. Scans: every label of every scan. Replay: the "
            "estimates of a loop over `Localizer.step` against `estimate.tum`.",
            "",
            "| command | data | API from a path / scan | API from a LasData |",
            "|---|---|---|---|",
            *rows,
            "",
        ]
    )
    a.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
