"""The LiDAR start speed (railseg.localization.replay_inputs.scan_speed) on a forward-facing
unit: a fixed beam pattern over ballast that looks the same along the track."""

from __future__ import annotations

import numpy as np

from railseg.localization.config import LocalizationConfig
from railseg.localization.replay_inputs import scan_speed
from railseg.localization.trip_io import read_trip
from synthetic.trip import generate_trip


def test_the_start_speed_of_a_120_degree_unit_is_the_trains(tmp_path) -> None:
    """The demo's trip (seed 7, the generic 120-degree unit at 32 channels, 38 m/s): a
    point-to-point cost once gave 0 m/s here; point to plane finds the motion (within 10 %),
    and two identical scans give 0."""
    trip = generate_trip(tmp_path / "t", seed=7, duration=0.3, poles="many", channels=32)
    tr = read_trip(trip)
    dt = float(tr.times[1] - tr.times[0])
    true = float(np.linalg.norm(tr.poses[1][:3, 3] - tr.poses[0][:3, 3]) / dt)
    cfg = LocalizationConfig().odometry
    assert true > 30.0
    assert abs(scan_speed(tr.scan(0), tr.scan(1), cfg, dt) - true) < 0.1 * true
    assert scan_speed(tr.scan(0), tr.scan(0), cfg, dt) == 0.0
