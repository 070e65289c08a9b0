"""The slow odometry's point-to-plane shift (railseg.localization.plane_shift): a beam pattern
that samples a wall at the same sensor-relative places every scan tells no motion; the poles
facing the track do, and SlowShift finds it where ICP reported none."""

from __future__ import annotations

import numpy as np
import pytest

from railseg.localization.odometry import Odometry, OdometryConfig, se2
from railseg.localization.plane_shift import FineShift, PlaneCost, SlowShift, best_shift, thin


def _scan(s: float, poles: bool = True) -> np.ndarray:
    """The sensor at x = s: a wall 5 m to the left sampled by a fixed pattern (the same points
    in the sensor's frame at every s) and, with ``poles``, three poles 3 m to the right."""
    xr, zr = np.meshgrid(np.arange(2.0, 50.0, 0.5), np.arange(0.5, 6.0, 0.5))
    wall = np.column_stack([xr.ravel(), np.full(xr.size, 5.0), zr.ravel()])
    if not poles:
        return wall
    th, z = np.meshgrid(np.linspace(0.2, np.pi - 0.2, 12), np.arange(0.5, 7.0, 0.25))
    cyl = [
        np.column_stack(
            [xc + 0.15 * np.cos(th.ravel()), -3.0 + 0.15 * np.sin(th.ravel()), z.ravel()]
        )
        for xc in (12.0, 27.0, 41.0)
    ]
    return np.vstack([wall, *[c - (s, 0.0, 0.0) for c in cyl]])


def test_slow_shift_finds_the_motion_icp_did_not_report() -> None:
    slow = SlowShift()
    assert slow.refine(thin(_scan(0.0)), 0.0, 0.0, 0.0) == 0.0  # the keyframe
    got = [slow.refine(thin(_scan(0.07 * k)), 0.0, 0.0, 0.0) for k in (1, 2, 3, 4)]
    assert np.all(np.abs(np.array(got) - 0.07) < 0.025), got  # ICP said no motion
    assert abs(sum(got) - 0.28) < 0.02, got  # against the keyframe: no drift


def test_a_surface_that_does_not_change_along_the_track_keeps_icps_motion() -> None:
    slow = SlowShift()
    slow.refine(thin(_scan(0.0, poles=False)), 0.0, 0.0, 0.0)
    assert slow.refine(thin(_scan(0.07, poles=False)), 0.02, 0.0, 0.0) == 0.02


def test_best_shift_on_a_known_cost() -> None:
    x, c = best_shift(lambda d: (d - 0.237) ** 2, 0.0)
    assert abs(x - 0.237) < 0.006 and c < 1e-4
    ref = thin(_scan(0.0))
    cost = PlaneCost(ref)
    assert cost(ref) < 1e-9 and cost(ref + (0.0, 0.0, 5.0)) > cost(ref)


def _ground() -> np.ndarray:
    """Flat ground on a fixed grid in the sensor's frame (a pattern that moves with it)."""
    xr, yr = np.meshgrid(np.arange(3.0, 40.0, 0.4), np.arange(-8.0, 8.0, 0.4))
    return np.column_stack([xr.ravel(), yr.ravel(), np.zeros(xr.size)])


def test_odometry_leaving_a_stop_sees_the_motion_only_with_the_slow_refinement() -> None:
    """KISS-ICP on the fixed pattern: about nothing of 2.03 m at 0.07 m a scan (and with both
    refinements off: the fine one would refine every scan then)."""
    moved = {}
    for slow in (0.0, 1.0):
        odo = Odometry(OdometryConfig(slow_refine_m=slow, fine_refine=slow > 0))
        motion, total = np.eye(4), 0.0
        for k in range(30):
            step = odo.step(np.vstack([_scan(0.07 * k), _ground()]), motion)
            if k:
                total += step.dx
                motion = se2(step.dx, step.dy, step.dyaw)
        moved[slow] = total
    assert moved[0.0] < 0.3 and abs(moved[1.0] - 0.07 * 29) < 0.2, moved


def test_odometry_off_switch_and_keyframe_reset() -> None:
    odo = Odometry(OdometryConfig(slow_refine_m=0.0))
    assert odo.cfg.slow_refine_m == 0.0 and odo.slow.key is None
    slow = SlowShift(keyframe_m=0.1)
    slow.refine(thin(_scan(0.0)), 0.0, 0.0, 0.0)
    first = slow.key
    slow.refine(thin(_scan(0.15)), 0.15, 0.0, 0.0)  # past keyframe_m: renewed at this scan
    assert slow.key is not first and np.allclose(slow.pose, np.eye(3))
    slow.reset()
    assert slow.key is None


def test_fine_shift_corrects_a_short_icp_motion_at_speed() -> None:
    """At 1.5 m a scan, ICP's guess 0.1 m short on the fixed wall pattern: the poles that
    face the track give the motion to a centimetre; the first scan only keeps its cloud."""
    fine = FineShift()
    assert fine.refine(thin(_scan(0.0)), se2(0.0, 0.0, 0.0)) is None
    got = [fine.refine(thin(_scan(1.5 * k)), se2(1.4, 0.0, 0.0)) for k in (1, 2, 3)]
    assert all(g is not None and abs(g - 1.5) < 0.01 for g in got), got


def test_fine_shift_keeps_icps_motion_where_nothing_faces_the_track() -> None:
    fine = FineShift()
    fine.refine(thin(_scan(0.0, poles=False)), se2(0.0, 0.0, 0.0))
    assert fine.refine(thin(_scan(1.5, poles=False)), se2(1.4, 0.0, 0.0)) is None


def test_slow_shift_takes_at_most_max_drop_off_icps_motion() -> None:
    """ICP reports 0.5 m where the scan moved 0.2 m: unguarded the keyframe finds 0.2 m; the
    guard keeps 90 % of ICP's motion (a lowered motion became ICP's next guess and ICP followed
    it down to a standstill at speed), and raising ICP's motion stays free."""
    free, guarded = SlowShift(max_drop=np.inf), SlowShift()
    for slow in (free, guarded):
        slow.refine(thin(_scan(0.0)), 0.0, 0.0, 0.0)
    assert abs(free.refine(thin(_scan(0.2)), 0.5, 0.0, 0.0) - 0.2) < 0.03
    assert guarded.refine(thin(_scan(0.2)), 0.5, 0.0, 0.0) == pytest.approx(0.45)
    up = SlowShift()
    up.refine(thin(_scan(0.0)), 0.0, 0.0, 0.0)
    assert abs(up.refine(thin(_scan(0.2)), 0.05, 0.0, 0.0) - 0.2) < 0.03
