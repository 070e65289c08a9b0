"""Property test: any number for any numeric option gives exit 0 or 2, never a traceback.

Generation is replaced by a recorder, so wide and wild values (NaN, inf, negative, huge) are
fast; what reaches the recorder must lie in the documented range. A few real tiny runs at the
edges of the ranges follow.
"""

from __future__ import annotations

import contextlib
import io
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from synthetic.cli import main
from synthetic.limits import RANGES

ALS = ["tiles", "seed", "start", "size", "density", "tracks", "gauge", "look-tilt"]
TRIP = ["seed", "duration", "gauge", "channels", "columns", "hfov-deg", "rate-hz",
        "max-range-m", "gnss-rate-hz"]  # fmt: skip

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.sampled_from([0, -1, 1, 2**32, 1e-9, 0.05, 600.0, 1e308, "1e9", "nan", "-inf"]),
    *(st.sampled_from([r.lo, r.hi]) for r in RANGES.values()),
)


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue()


def _in_range(name: str, value) -> bool:
    r = RANGES[name]
    v = float(value)
    return r.lo <= v <= r.hi and (not r.integer or v == int(v))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(command=st.sampled_from(["als", "trip"]), data=st.data())
def test_numeric_options_exit_0_or_2(tmp_path_factory, command, data):
    names = ALS if command == "als" else TRIP
    chosen = data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=4, unique=True))
    values = {n: data.draw(numbers, label=n) for n in chosen}
    argv = [command, str(tmp_path_factory.mktemp("fuzz") / "out")]
    for n, v in values.items():
        argv += [f"--{n}", str(v)]
    calls = []
    target = (
        "synthetic.tiles.generate_tiles" if command == "als" else "synthetic.trip.generate_trip"
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(target, lambda *a, **k: calls.append((a, k)) or [])
        code, err = _run(argv)
    assert code in (0, 2), (argv, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.startswith("error: ") and err.count("\n") == 1, err
    else:
        assert len(calls) == 1 and all(_in_range(n, v) for n, v in values.items()), argv
        if command == "trip":
            dur, rate = float(values.get("duration", 60)), float(values.get("rate-hz", 10))
            assert dur * rate >= 1 and math.isfinite(dur)


@pytest.mark.parametrize(
    "args",
    [
        ["als", "--size", "10", "--density", "1", "--tracks", "4", "--gauge", "2.0"],
        ["als", "--size", "10", "--density", "60", "--gauge", "0.6", "--seed", str(2**32 - 1)],
        [
            "trip",
            "--duration",
            "0.05",
            "--rate-hz",
            "20",
            "--channels",
            "1",
            "--columns",
            "1",
            "--hfov-deg",
            "360",
            "--max-range-m",
            "2",
            "--gnss-rate-hz",
            "1",
            "--gauge",
            "0.6",
        ],
    ],
)
def test_edges_of_the_ranges_run(tmp_path, args):
    code, err = _run([args[0], str(tmp_path / "out"), *args[1:], "--no-progress"])
    assert code == 0, err
