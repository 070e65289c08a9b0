"""``train.py`` when things go wrong: empty data folders, failed and interrupted fits, and
``prepare`` into a folder that already holds a prepared set (issue 22, items 12-15)."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml

from railseg.net.module import RailSegModule

ROOT = Path(__file__).resolve().parents[2]
TINY = {"widths": [8, 8, 8, 8], "point_width": 8}

torch.set_num_threads(1)  # 2 threads on a loaded 2-core machine are far slower


def _train_cli():
    spec = importlib.util.spec_from_file_location("railseg_train_cli", ROOT / "train.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _fit_args(save_dir: Path, train: list[Path], val: list[Path], epochs: int = 1) -> list[str]:
    """A tiny, fast ``fit`` (the sizes of tests/net/test_net_train.py)."""
    return [
        "fit",
        "--config",
        str(ROOT / "configs" / "net_als.yaml"),
        "--trainer.max_epochs",
        str(epochs),
        "--trainer.logger.init_args.save_dir",
        str(save_dir),
        "--trainer.enable_progress_bar",
        "false",
        "--model.net",
        yaml.safe_dump(TINY, default_flow_style=True).strip(),
        "--data.train_truth",
        "[" + ", ".join(map(str, train)) + "]",
        "--data.val_truth",
        "[" + ", ".join(map(str, val)) + "]",
        "--data.samples_per_epoch",
        "2",
        "--data.augment.max_points",
        "2000",
        "--data.val_window_m",
        "30",
    ]


def _versions(save_dir: Path) -> list[str]:
    runs = save_dir / "net_als"
    return sorted(p.name for p in runs.iterdir()) if runs.is_dir() else []


def _never_trains(monkeypatch):
    def step(self, batch, batch_idx):
        raise AssertionError("training started")

    monkeypatch.setattr(RailSegModule, "training_step", step)


def test_empty_validation_folder_is_one_line_and_exit_2_before_training(
    small_tile, tmp_path, capsys, monkeypatch
):
    _never_trains(monkeypatch)
    empty = tmp_path / "val"
    empty.mkdir()
    save = tmp_path / "runs"
    rc = _train_cli().run(_fit_args(save, [small_tile["dir"]], [empty]))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == (
        f"error: {empty}: no validation data: the folder (data.val_truth) has no LAS/LAZ "
        "truth tiles"
    )
    assert not save.exists()  # no run folder, not even an empty one


def test_no_validation_data_with_early_stopping_is_one_line_before_training(
    small_tile, tmp_path, capsys, monkeypatch
):
    _never_trains(monkeypatch)
    save = tmp_path / "runs"
    rc = _train_cli().run(_fit_args(save, [small_tile["dir"]], []))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == (
        "error: no validation data (data.val_truth is empty) for EarlyStopping on val/miou: "
        "set data.val_truth, or remove the callback"
    )
    assert not save.exists()


def test_empty_training_folder_message_names_the_folder(small_tile, tmp_path, capsys):
    empty = tmp_path / "more_train"
    empty.mkdir()
    (empty / "tile_000_input.laz").write_bytes(b"")  # an input copy is not a truth tile
    save = tmp_path / "runs"
    rc = _train_cli().run(_fit_args(save, [small_tile["dir"], empty], [small_tile["dir"]]))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == (
        f"error: {empty}: no training data: the folder (data.train_truth) has no LAS/LAZ "
        "truth tiles"
    )
    assert not save.exists()


def test_failed_fit_removes_its_own_run_folder_and_no_earlier_one(small_tile, tmp_path, capsys):
    save = tmp_path / "runs"
    earlier = save / "net_als" / "version_0"
    earlier.mkdir(parents=True)
    (earlier / "config.yaml").write_text("an earlier run\n")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "tile_000.laz").write_text("not a LAS file")  # found when the trainer reads it
    train = _train_cli()
    for _ in range(2):
        rc = train.run(_fit_args(save, [bad], [small_tile["dir"]]))
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2
        assert err[-1] == f"error: {bad / 'tile_000.laz'}: not a LAS/LAZ file (no LASF signature)"
        assert _versions(save) == ["version_0"]
    assert (earlier / "config.yaml").read_text() == "an earlier run\n"


def test_fit_that_raises_leaves_no_run_folder(small_tile, tmp_path, monkeypatch):
    def step(self, batch, batch_idx):
        raise RuntimeError("boom in training")

    monkeypatch.setattr(RailSegModule, "training_step", step)
    save = tmp_path / "runs"
    with pytest.raises(RuntimeError, match="boom in training"):
        _train_cli().run(_fit_args(save, [small_tile["dir"]], [small_tile["dir"]]))
    assert _versions(save) == []
    assert not save.exists()  # nor the folders above it that the run created


def test_ctrl_c_before_any_checkpoint_removes_the_run_folder(
    small_tile, tmp_path, capsys, monkeypatch
):
    def step(self, batch, batch_idx):
        raise KeyboardInterrupt

    monkeypatch.setattr(RailSegModule, "training_step", step)
    before = signal.getsignal(signal.SIGINT)
    save = tmp_path / "runs"
    rc = _train_cli().run(_fit_args(save, [small_tile["dir"]], [small_tile["dir"]]))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 130
    version = save / "net_als" / "version_0"
    assert err[-1] == f"error: interrupted by SIGINT: no checkpoint saved, {version} removed"
    assert not save.exists()
    assert signal.getsignal(signal.SIGINT) is before  # Lightning's SIG_IGN does not outlive it


def test_failure_after_a_checkpoint_keeps_it_and_says_so(small_tile, tmp_path, capsys, monkeypatch):
    train_step = RailSegModule.training_step

    def step(self, batch, batch_idx):
        if self.current_epoch == 1:
            raise RuntimeError("boom in epoch 1")
        return train_step(self, batch, batch_idx)

    monkeypatch.setattr(RailSegModule, "training_step", step)
    save = tmp_path / "runs"
    with pytest.raises(RuntimeError, match="boom in epoch 1"):
        _train_cli().run(_fit_args(save, [small_tile["dir"]], [small_tile["dir"]], epochs=2))
    run = save / "net_als" / "version_0"
    ckpts = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert "last.ckpt" in ckpts and any(p.startswith("best-000-") for p in ckpts)
    err = capsys.readouterr().err.strip().splitlines()
    line = next(x for x in err if x.startswith("fit failed: "))
    assert line.startswith(f"fit failed: kept {run} with 2 checkpoint(s): ")
    assert "checkpoints/last.ckpt" in line and "checkpoints/best-000-" in line


def test_ctrl_c_after_a_checkpoint_keeps_the_run_and_names_it(small_tile, tmp_path):
    save = tmp_path / "runs"
    args = _fit_args(save, [small_tile["dir"]], [small_tile["dir"]], epochs=1000)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
    run = save / "net_als" / "version_0"
    last = run / "checkpoints" / "last.ckpt"
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "train.py"), *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # a Ctrl-C as at a terminal: a shell's background job (CI) inherits SIGINT ignored, and
        # Python then keeps it ignored (`train.py` run so cannot be stopped by SIGINT at all)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 90
        while not last.is_file() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert last.is_file(), "no checkpoint was saved"
        time.sleep(0.3)  # let the save finish
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    lines = err.strip().splitlines()
    assert proc.returncode == 130, err
    assert lines[-1].startswith(f"error: interrupted by SIGINT: kept {run} with ")
    assert "checkpoints/last.ckpt" in lines[-1]
    assert last.is_file() and (run / "config.yaml").is_file()
    assert _versions(save) == ["version_0"]


def test_prepare_refuses_an_earlier_prepared_set_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "data"
    prepare = ["prepare", "--out", str(out), "--count", "1", "--val-count", "0", "--size", "30"]
    train = _train_cli()
    assert train.run(prepare) == 0
    tile = out / "train" / "tile_000.laz"
    first = tile.read_bytes()
    capsys.readouterr()
    rc = train.run([*prepare, "--train-seed", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err == [
        f"error: {out}: already holds a prepared set (train/); choose another --out, or pass "
        "--overwrite to replace it"
    ]
    assert tile.read_bytes() == first  # nothing deleted, nothing rewritten
    assert sorted(p.name for p in (out / "train").iterdir()) == [
        "tile_000.json",
        "tile_000.laz",
        "tile_000_input.laz",
    ]
    assert train.run([*prepare, "--train-seed", "1", "--overwrite"]) == 0
    assert tile.read_bytes() != first  # replaced by the new seed's tile
    assert "--overwrite" in train.__doc__


def test_prepare_passes_overwrite_to_the_generator_only_when_asked(tmp_path):
    train = _train_cli()
    plain = train.prepare_commands(tmp_path, "als", 1, 2, 3, 1, 80.0)
    assert all("--overwrite" not in c for c in plain)
    forced = train.prepare_commands(tmp_path, "scan", 1, 2, 6, 2, 80.0, trips=2, overwrite=True)
    assert len(forced) == 3 and all(c[-1] == "--overwrite" for c in forced)
    (tmp_path / "val").mkdir()
    assert train.prepared_set(tmp_path) == []  # an empty folder is no prepared set
    (tmp_path / "val" / "x").write_text("")
    assert train.prepared_set(tmp_path) == ["val/"]
