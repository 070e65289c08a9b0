"""The mix of catenary mast designs of a scene, drawn per trip (``--randomise``) or given.

A scene without a :class:`MastDesigns` keeps its one ``SceneParams.mast_type`` and its portal
rule (the defaults, byte for byte). With one, every structure :mod:`synthetic.ohl` places is
drawn from the mix: side masts among ``h_beam``, ``lattice`` and ``concrete`` (shapes and
dimensions in :mod:`synthetic.mast_shapes`), structures across a group of tracks among
``portal`` (two legs and a beam, one instance) and ``head_span`` (two tall masts, one instance,
with cross-span wires). A group of two tracks gets a cross structure with ``cross_prob``,
one of three or more always. Restricting the designs to one (``designs=("lattice",)``) gives
a held-out-design trip: side masts are all of it; a design left out never appears, except
that a group of three or more tracks still gets a portal when neither cross design is allowed
(recorded as design ``portal``). Portal legs are H-beam or lattice, of an allowed one where
there is one (else H-beam); head-span legs lattice (heavy H-beam where only H-beam is
allowed). With only cross designs, single tracks get portals or head-spans too.

Each mast's truth record gains ``design`` (one of :data:`DESIGNS`) and ``dims``;
``truth["mast_designs"]`` holds the mix and the count per design, ``truth["head_spans"]``
each head-span's span, sag and cross-span heights.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synthetic.mast_shapes import draw_dims

DESIGNS = ("h_beam", "lattice", "concrete", "portal", "head_span")
SIDE, CROSS = DESIGNS[:3], DESIGNS[3:]
ATTR = "mast_designs_spec"  # the SceneParams attribute (not a field) that carries a spec


def parse(designs) -> tuple[str, ...]:
    """``"h_beam,lattice"`` or a sequence of names -> the names, checked and deduplicated."""
    names = designs.split(",") if isinstance(designs, str) else list(designs)
    out = tuple(dict.fromkeys(str(n).strip() for n in names if str(n).strip()))
    bad = [n for n in out if n not in DESIGNS]
    if bad or not out:
        raise ValueError(f"mast designs must be among {', '.join(DESIGNS)} (got {designs!r})")
    return out


def check_option(designs: str | None) -> None:
    """Refuse a ``--mast-designs`` value that :func:`parse` cannot read (one line)."""
    from synthetic.limits import SettingError

    if designs is None:
        return
    try:
        parse(designs)
    except ValueError as exc:
        raise SettingError(f"--mast-designs: {exc}") from None


@dataclass
class MastDesigns:
    """Which designs a scene's masts are drawn from, their weights and the cross chance."""

    weights: dict[str, float]
    cross_prob: float = 0.5
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0), repr=False)

    def _pick(self, names) -> str:
        w = np.array([self.weights.get(n, 0.0) for n in names])
        return str(names[int(self.rng.choice(len(names), p=w / w.sum()))])

    def _allowed(self, group) -> list[str]:
        return [n for n in group if self.weights.get(n, 0.0) > 0]

    def cross(self, n_tracks: int) -> str | None:
        """The cross structure over a group of ``n_tracks`` tracks, or None (side masts)."""
        side, cross = self._allowed(SIDE), self._allowed(CROSS)
        if not cross:
            return "portal" if n_tracks >= 3 else None
        if not side or n_tracks >= 3:
            return self._pick(cross)
        if n_tracks == 2 and self.rng.random() < self.cross_prob:
            return self._pick(cross)
        return None

    def mast(self, cross: str | None) -> tuple[str, dict]:
        """The design and dimensions of one mast (a leg of ``cross`` if given)."""
        if cross is None:
            design = self._pick(self._allowed(SIDE))
            return design, draw_dims(design, self.rng)
        legs = self._allowed(("h_beam", "lattice"))
        if cross == "head_span":  # lattice legs, heavy H-beams where lattice is left out
            if legs == ["h_beam"]:
                return cross, {
                    **draw_dims("h_beam", self.rng),
                    "width": 0.3,
                    "depth": 0.45,
                    "leg": "h_beam",
                }
            return cross, {**draw_dims("head_span", self.rng), "leg": "lattice"}
        leg = self._pick(legs) if legs else "h_beam"
        return cross, {**draw_dims(leg, self.rng), "leg": leg}

    def extra_top(self, design: str) -> float:
        """Head-span masts stand 2.5-5 m taller than side masts (10-14 m above rail)."""
        return float(self.rng.uniform(2.5, 5.0)) if design == "head_span" else 0.0

    def summary(self, masts: list[dict]) -> dict:
        counts = {n: 0 for n in DESIGNS}
        for m in masts:
            counts[m["design"]] += 1
        return {"weights": dict(self.weights), "cross_prob": self.cross_prob, "counts": counts}


def draw(seed: int, randomise: bool = False, designs=None) -> MastDesigns | None:
    """The spec of a trip of ``seed``: None unless ``randomise`` or ``designs`` is given.

    ``randomise`` draws the weights from a flat Dirichlet over the designs (all five unless
    ``designs`` names some) and ``cross_prob`` from 0.2-0.8; given ``designs`` alone weigh
    equally with ``cross_prob`` 0.5. Everything comes from ``default_rng([seed, 101])``.
    """
    if designs is None and not randomise:
        return None
    names = parse(designs) if designs is not None else DESIGNS
    rng = np.random.default_rng([int(seed), 101])
    if randomise:
        w = rng.dirichlet(np.ones(len(names)))
        cross = float(rng.uniform(0.2, 0.8))
    else:
        w, cross = np.full(len(names), 1.0 / len(names)), 0.5
    return MastDesigns({n: float(x) for n, x in zip(names, w, strict=True)}, cross, rng)


def of(ctx) -> MastDesigns | None:
    """The spec a scene is built with (None: the scene's own mast type and portal rule)."""
    return getattr(ctx.params, ATTR, None)


def attach(params, spec: MastDesigns | None) -> None:
    """Give ``params`` (a SceneParams) the spec; it is no field, so truth["params"] keeps its
    keys and a scene without one is unchanged."""
    if spec is not None:
        setattr(params, ATTR, spec)
