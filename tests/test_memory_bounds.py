"""Memory grows with the points of a file, not with the area it spans (a real subprocess)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from railseg.io.las import write_points

# VmHWM of this process's own memory map: ru_maxrss would carry over the RSS that the parent
# (a large pytest process) had when it forked this child (Linux keeps it across exec).
PEAK = """
import sys
from railseg.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
else:
    code = 0
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")][0]
print(code, int(hwm.split()[1]) // 1024)
"""


def _scatter(path, n: int, span_m: float, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    xyz = np.column_stack(
        [rng.uniform(0, span_m, n), rng.uniform(0, span_m, n), rng.uniform(0, 30, n)]
    ) + [500000.0, 5700000.0, 0.0]
    write_points(path, xyz, classification=np.ones(n, np.uint8))


def test_a_thousand_points_over_100_km_run_in_under_500_mb(tmp_path):
    src = tmp_path / "scatter.laz"
    _scatter(src, 1000, 100_000.0)
    for variant in ("robust", "seed"):
        out = tmp_path / f"out_{variant}.laz"
        args = ["segment", str(src), str(out), "--no-progress", "--variant", variant]
        r = subprocess.run(
            [sys.executable, "-c", PEAK, *args], capture_output=True, text=True, timeout=300
        )
        code, peak_mb = (int(v) for v in r.stdout.split()[-2:])
        assert code == 0, r.stderr
        assert peak_mb < 500, f"{variant}: peak RSS {peak_mb} MB"
        assert out.is_file()
