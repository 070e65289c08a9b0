"""``railseg.detect_poles``: the poles of one train-LiDAR scan, as ``segment-scans`` finds them.

:class:`PoleLabeller` holds what labelling a scan needs (the method, the loaded scan network,
the pole verifier, the portal merge); ``railseg segment-scans`` builds one with
:func:`labeller` and labels every scan of a trip with it, and :func:`detect_poles` labels one
scan with the same one, so the labels are the same. Each kept instance's foot (the mean xy
of its points, with a standard deviation growing with range) is found as the localization
finds it (:func:`railseg.localization.landmarks.check_instances`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from railseg import classes
from railseg.config import Settings, as_settings
from railseg.errors import InputError
from railseg.localization.landmarks import check_instances
from railseg.scans.labels import label_scan
from railseg.scans.pole_verify import Verifier, load_verifier, verifier_for
from railseg.scans.pole_width import WidthBounds

#: where the shipped scan model is (its card: railseg/models/scan.json)
SCAN_MODEL = Path(__file__).resolve().parents[1] / "models" / "scan.onnx"


@dataclass(frozen=True)
class PoleLabeller:
    """How scans are labelled (:func:`labeller`): the method and, for ``net``, the loaded
    scan network, the verifier, the confidence floor, the bounds on a pole's width
    (``scans.min_visible_width_m``, ``scans.max_reach_m``) and the portal merge.

    Example::

        lab = labeller("net", settings=Settings())
        codes = lab.label(scan)  # uint32 SemanticKITTI labels
    """

    method: str
    segmenter: object | None = None
    min_confidence: float = 0.0
    verifier: Verifier | None = None
    portals: bool = False
    widths: WidthBounds = WidthBounds()

    def label(self, points: np.ndarray) -> np.ndarray:
        """uint32 SemanticKITTI labels (LAS code | instance << 16) of one scan (N, 4).

        Example::

            lab.label(np.fromfile("000000.bin", np.float32).reshape(-1, 4))
        """
        return label_scan(
            points,
            self.method,
            self.segmenter,
            self.min_confidence,
            self.verifier,
            self.portals,
            self.widths,
        )


def labeller(
    method: str = "net",
    model: str | Path | None = None,
    settings: Settings | None = None,
    threads: int | None = None,
    min_confidence: float = 0.0,
    verify: bool | None = None,
    portals: bool | None = None,
) -> PoleLabeller:
    """The :class:`PoleLabeller` of ``segment-scans`` options: ``method`` classical or net,
    ``model`` the scan ONNX model (default: the shipped one), ``threads`` onnxruntime's
    (default ``net.threads``, else the cores), ``verify`` and ``portals`` the verifier and
    the portal merge (default: ``scans.verify_poles``, ``scans.merge_portals``; the verifier
    is ``scans.verifier``, else ``MODEL.verify.json`` beside the model, else the shipped
    one: :func:`railseg.scans.pole_verify.verifier_for`). The model
    and verifier are loaded and checked here (one line for a missing or wrong one).

    Example::

        lab = labeller("classical")
    """
    from railseg.net.runtime import loaded
    from railseg.threads import onnx_threads

    if method not in ("classical", "net"):
        raise InputError(method, "unknown --method; use classical or net")
    settings = settings or Settings()
    cfg = settings.scans
    portals = cfg.merge_portals if portals is None else portals
    if method == "classical":
        return PoleLabeller("classical", portals=portals)
    path = Path(model) if model is not None else SCAN_MODEL
    net = loaded(path, onnx_threads(threads or settings.net.threads, 0), "scan")
    use = cfg.verify_poles if verify is None else verify
    verifier = load_verifier(verifier_for(path, cfg.verifier)) if use else None
    widths = WidthBounds(cfg.min_visible_width_m, cfg.max_reach_m)
    return PoleLabeller("net", net, min_confidence, verifier, portals, widths)


@dataclass(frozen=True)
class ScanPoles:
    """The poles of one scan (:func:`detect_poles`), sensor frame, every point in input order.

    - ``classes``: (N,) uint8 training index (4 mast or pole, 0 other: :mod:`railseg.classes`);
    - ``instance``: (N,) uint32 pole instance id per point (0: none);
    - ``labels``: (N,) uint32 SemanticKITTI label as ``segment-scans`` writes it;
    - ``ids``, ``feet``, ``sigma``, ``n_points``, ``height``: per pole kept as a landmark
      (enough points, tall, thin, upright and in range: ``localization.landmarks``), its
      instance id, foot (P, 2; m), the foot's standard deviation (m), points and height
      extent (m).

    Example::

        poles = railseg.detect_poles(scan)
        for (x, y), s in zip(poles.feet, poles.sigma):
            print(f"pole at {x:.1f}, {y:.1f} ± {s:.2f} m")
    """

    classes: np.ndarray
    instance: np.ndarray
    labels: np.ndarray
    ids: np.ndarray
    feet: np.ndarray
    sigma: np.ndarray
    n_points: np.ndarray
    height: np.ndarray

    def __len__(self) -> int:
        return len(self.feet)


def detect_poles(
    points: np.ndarray,
    method: str = "net",
    model: str | Path | None = None,
    config: Settings | str | Path | Mapping[str, Any] | None = None,
) -> ScanPoles:
    """Find the catenary masts and poles in one scan of a train's LiDAR (sensor frame).

    ``points`` is an (N, 4) array of x, y, z, intensity (an (N, 3) array: intensity 0) as
    in a ``velodyne/*.bin`` scan; ``method`` ``"net"`` (the scan network, its pole verifier
    and the portal merge, as ``railseg segment-scans`` runs them) or ``"classical"`` (the rule
    pole detector); ``model`` a scan ONNX model (default: the shipped one); ``config`` the
    settings (``scans`` and ``localization.landmarks`` are read). The labels equal those
    ``railseg segment-scans`` writes for the scan. Bad input raises
    :class:`~railseg.errors.InputError`.

    Example:
        >>> import numpy as np, railseg
        >>> rng = np.random.default_rng(1)
        >>> pole = np.column_stack([8 + rng.normal(0, .05, (300, 2)), rng.uniform(0, 7, 300)])
        >>> ground = np.column_stack([rng.uniform(-30, 30, (3000, 2)), np.zeros(3000)])
        >>> found = railseg.detect_poles(np.vstack([pole, ground]), method="classical")
        >>> len(found), found.feet.round(1).tolist()
        (1, [[8.0, 8.0]])
    """
    settings = as_settings(config)
    pts = scan_points(points)
    lab = labeller(method, model, settings)
    labels = lab.label(pts)
    idx, inst = classes.codes_to_indices(labels & 0xFFFF), (labels >> 16).astype(np.uint32)
    det = check_instances(pts[:, :3], inst.astype(np.int64), settings.localization.landmarks)
    ids = det.ids.astype(np.uint32)
    return ScanPoles(idx, inst, labels, ids, det.foot_xy, det.sigma, det.n_points, det.height)


def scan_points(points: object) -> np.ndarray:
    """One scan as the float32 (N, 4) array the labellers read; one-line errors otherwise.

    Example::

        scan_points(np.zeros((10, 3)))  # intensity 0 added
    """
    a = np.asarray(points) if not isinstance(points, np.ndarray) else points
    if a.ndim != 2 or a.shape[1] not in (3, 4) or not np.issubdtype(a.dtype, np.number):
        raise InputError("<scan>", f"a scan must be an (N, 3) or (N, 4) array, got {a.shape}")
    a = np.asarray(a, np.float32)
    if not np.isfinite(a[:, :3]).all():
        raise InputError("<scan>", "scan has NaN or infinite coordinates")
    if a.shape[1] == 3:
        a = np.column_stack([a, np.zeros(len(a), np.float32)])
    return a
