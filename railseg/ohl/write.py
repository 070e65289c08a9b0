"""Write the report: ``ohl.gpkg`` (pyogrio / GDAL), the CSVs, the plots and ``summary.json``.

Everything is written into a folder that :func:`railseg.io.atomic_dir.atomic_folder` moves into
place once complete, so an interrupted run leaves no half report.
"""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import numpy as np
import shapely

from railseg.ohl import tables
from railseg.ohl.measure import OhlResult

#: layer name -> (table builder, OGR geometry type)
LAYERS = {
    "masts": (tables.masts, "Point"),
    "spans": (tables.spans, "LineString"),
    "exceedances": (tables.exceedances, "Point"),
    "wires": (tables.wires, "LineString"),
}


def _field(values: np.ndarray) -> np.ndarray:
    return values.astype(object) if values.dtype == object else values


def write_gpkg(r: OhlResult, path: Path) -> None:
    """Every layer of :data:`LAYERS` into one GeoPackage, in the tiles' CRS."""
    from pyogrio.raw import write

    for k, (name, (build, kind)) in enumerate(LAYERS.items()):
        cols, geom = build(r)
        wkb = np.array([shapely.to_wkb(g) for g in geom], dtype=object)
        with warnings.catch_warnings():  # GDAL notes the Z it finds in the 2D-declared type
            warnings.simplefilter("ignore", RuntimeWarning)
            # tiles without a CRS: the run summary says so once, pyogrio would on every layer
            warnings.filterwarnings("ignore", "'crs' was not provided", UserWarning)
            write(
                str(path),
                wkb,
                [_field(v) for v in cols.values()],
                list(cols),
                layer=name,
                driver="GPKG",
                geometry_type=kind,
                crs=r.survey.crs_wkt,
                append=k > 0,
            )


def _text(v: object) -> str:
    if isinstance(v, float | np.floating):
        return "" if not np.isfinite(v) else f"{v:.4f}"
    return str(v)


def write_csv(cols: tables.Table, path: Path) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh)
        out.writerow(list(cols))
        n = len(next(iter(cols.values()))) if cols else 0
        for j in range(n):
            out.writerow([_text(c[j]) for c in cols.values()])


def summary(r: OhlResult) -> dict:
    """The figures of the summary page and of ``summary.json``."""
    kinds: dict[str, int] = {}
    for e in r.exceedances:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    h = np.concatenate([w.height[w.found] for w in r.contact]) if r.contact else np.zeros(0)
    measured = sum(int(w.found.sum()) for w in r.contact)
    return {
        "tiles": [str(p) for p in r.survey.tiles],
        "set_aside": [[str(p), why] for p, why in r.survey.set_aside],
        "tracks": len(r.frames),
        # metres of track as stations (one a metre), the unit the wire is measured in
        "track_km": round(sum(len(f) for f in r.frames) / 1000, 3),
        "contact_wire_measured_km": round(measured / 1000, 3),
        "masts": len(r.masts),
        "spans": sum(sp.electrified for sp in r.spans),
        "not_electrified_stretches": sum(not sp.electrified for sp in r.spans),
        "contact_height_m": {
            "min": float(h.min()) if len(h) else None,
            "median": float(np.median(h)) if len(h) else None,
            "max": float(h.max()) if len(h) else None,
        },
        "design_height_m": [None if not np.isfinite(d) else round(d, 3) for d in r.design_heights],
        "objects_in_envelope": len(r.objects),
        "exceedances": kinds,
        "crs": r.survey.crs_wkt is not None,
    }


def write_report(r: OhlResult, folder: Path, plots: bool = True) -> dict:
    """The whole report into ``folder``; returns the summary."""
    write_gpkg(r, folder / "ohl.gpkg")
    for name in ("spans", "masts", "exceedances"):
        write_csv(getattr(tables, name)(r)[0], folder / f"{name}.csv")
    write_csv(tables.profile(r), folder / "profile.csv")
    info = summary(r)
    if plots:
        from railseg.ohl.plots import plot_all

        info["plots"] = [p.name for p in plot_all(r, folder / "plots")]
    (folder / "summary.json").write_text(json.dumps(info, indent=1), encoding="utf-8")
    return info
