"""One source for the gauge: the map's ``gauge`` tag where a way has one, else the setting
``classical.rails.gauge``; the neighbour-track term and the bend term both get it per scan."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from loc_trips import make_trip

from railseg.classical.config import RailsConfig
from railseg.localization import replay_scans
from railseg.localization.config import LocalizationConfig
from railseg.localization.replay import replay
from railseg.localization.tracks_seen import head_distance


@pytest.fixture(scope="module")
def trip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_trip(tmp_path_factory.mktemp("g") / "trip", scans=6)


def _gauges_seen(trip: Path, out: Path, monkeypatch, rails: RailsConfig) -> set[float]:
    seen: set[float] = set()
    real_view, real_bend = replay_scans.tracks_in_view, replay_scans.detect_bend

    def view(pts, cfg, r, gauge):
        seen.add(("tracks_seen", round(gauge, 4)))
        return real_view(pts, cfg, r, gauge)

    def bend(pts, cfg, r, gauge):
        seen.add(("bend", round(gauge, 4)))
        return real_bend(pts, cfg, r, gauge)

    monkeypatch.setattr(replay_scans, "tracks_in_view", view)
    monkeypatch.setattr(replay_scans, "detect_bend", bend)
    cfg = LocalizationConfig()
    cfg.odometry.deskew = False
    cfg.filter.particles = 100
    replay(trip, out, landmarks="classical", cfg=cfg, progress=False, rails=rails)
    return seen


def test_a_1524_mm_map_gives_its_gauge_to_tracks_seen_and_bend(trip, tmp_path, monkeypatch):
    finnish = tmp_path / "fi"
    shutil.copytree(trip, finnish)
    osm = (finnish / "map.osm").read_text()
    (finnish / "map.osm").write_text(
        osm.replace('v="rail"/>', 'v="rail"/><tag k="gauge" v="1524"/>')
    )
    rails = RailsConfig()  # 1.435 m by default: the map's tag wins
    assert _gauges_seen(finnish, tmp_path / "a", monkeypatch, rails) == {
        ("tracks_seen", 1.524),
        ("bend", 1.524),
    }
    assert head_distance(rails, 1.524) == round(1.524 + rails.head_width, 4)


def test_without_a_gauge_tag_the_rail_setting_is_used(trip, tmp_path, monkeypatch):
    rails = RailsConfig(gauge=1.0)  # a metre-gauge network, set by the user
    assert _gauges_seen(trip, tmp_path / "b", monkeypatch, rails) == {
        ("tracks_seen", 1.0),
        ("bend", 1.0),
    }
