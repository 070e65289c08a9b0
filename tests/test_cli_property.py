"""A property test of the whole CLI: any argument list ends in exit 0 or 2, never a traceback."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from lasfiles import make_las

from railseg.cli import main

EXAMPLES = int(os.environ.get("RAILSEG_FUZZ_EXAMPLES", "40"))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("fuzz_inputs")
    tiles = d / "tiles"
    tiles.mkdir()
    make_las(tiles / "a.las", n=300, seed=1)
    make_las(tiles / "b.laz", n=300, seed=2)
    (d / "empty").mkdir()
    (d / "notes.txt").write_text("not a point cloud\n")
    (d / "bad.yaml").write_text("io: [1, 2\n")
    (d / "ok.yaml").write_text("io:\n  chunk_size: 100\n")
    (d / "[red]x[bold] y.las").write_bytes(b"LASF" + b"\0" * 10)
    return {
        "tile": tiles / "a.las",
        "laz": tiles / "b.laz",
        "dir": tiles,
        "empty": d / "empty",
        "text": d / "notes.txt",
        "bad_yaml": d / "bad.yaml",
        "ok_yaml": d / "ok.yaml",
        "markup": d / "[red]x[bold] y.las",
        "missing": d / "missing.laz",
    }


COMMANDS = ["segment", "info", "evaluate", "dump-config", "--help", "--version", "frobnicate"]
OPTIONS = [
    "--method", "--variant", "--config", "-c", "--markdown", "--progress", "--no-progress",
    "--help", "classical", "robust", "seed", "net", "", "-", "--", "1e9", "nan", "-5",
]  # fmt: skip
TOKENS = st.one_of(
    st.sampled_from(OPTIONS),
    st.sampled_from(["@tile", "@laz", "@dir", "@empty", "@text", "@bad_yaml", "@ok_yaml"]),
    st.sampled_from(["@markup", "@missing", "@out", "@out/", "@out/x.laz", "@out/y.las"]),
    st.text(alphabet="abc-_./[]", max_size=8),
)


def _materialise(token: str, inputs: dict[str, Path], out: Path) -> str:
    if not token.startswith("@"):
        return token
    name, _, rest = token[1:].partition("/")
    if name == "out":
        return str(out) + ("/" + rest if rest else ("/" if token.endswith("/") else ""))
    return str(inputs[name])


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(command=st.sampled_from(COMMANDS), rest=st.lists(TOKENS, max_size=6))
@example(command="segment", rest=["@tile", "@out/x.laz", "--no-progress"])
@example(command="segment", rest=["@dir", "@out/", "--variant", "seed", "--no-progress"])
@example(command="segment", rest=["@laz", "@out", "-c", "@ok_yaml", "--method", "classical"])
@example(command="evaluate", rest=["@tile", "@laz", "--markdown", "@out/x.md"])
@example(command="info", rest=["@markup"])
def test_any_argument_list_exits_0_or_2(inputs, capsys, command, rest):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        args = [command, *(_materialise(t, inputs, out) for t in rest)]
        try:
            main(args)
            code = 0
        except SystemExit as exc:
            code = exc.code
        captured = capsys.readouterr()
    assert code in (0, 2), (args, code, captured.err[-2000:])
    assert "Traceback" not in captured.err + captured.out, args


SYN_COMMANDS = ["als", "trip", "preview", "--help", "frobnicate", ""]
SYN_OPTIONS = [
    "--tiles", "--seed", "--size", "--density", "--tracks", "--gauge", "--survey", "--overwrite",
    "--duration", "--poles", "--sensor", "--randomise", "--las", "--no-progress", "-o", "--slab",
    "helicopter", "uav", "many", "few", "os1-64", "3", "0", "-5", "nan", "inf", "1e9", "x",
]  # fmt: skip


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    command=st.sampled_from(SYN_COMMANDS),
    rest=st.lists(
        st.one_of(st.sampled_from(SYN_OPTIONS), st.sampled_from(["@out", "@tile"])), max_size=6
    ),
)
def test_synthetic_and_demo_argument_lists_exit_0_or_2(inputs, capsys, monkeypatch, command, rest):
    """The generator and demo CLIs, with the heavy work replaced by recorders."""
    import demo
    import synthetic.cli

    where = Path(tempfile.gettempdir())
    for target, result in (
        ("synthetic.tiles.generate_tiles", []),
        ("synthetic.trip.generate_trip", where),
        ("synthetic.preview.render", where),
        ("demo.pipeline.run", where),
    ):
        monkeypatch.setattr(target, lambda *a, _r=result, **k: _r)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        args = [_materialise(t, inputs, out) for t in rest]
        for entry, argv in ((synthetic.cli.main, [command, *args]), (demo.main, args)):
            try:
                code = entry([a for a in argv if a != ""]) or 0
            except SystemExit as exc:
                code = exc.code
            captured = capsys.readouterr()
            assert code in (0, 2), (argv, code, captured.err[-2000:])
            assert "Traceback" not in captured.err + captured.out, argv
