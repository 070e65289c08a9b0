"""DDP training on CPU (gloo): disjoint per-rank shards, and 2 processes against one.

Traps handled here (and why the DDP run is a subprocess of ``python train.py``):

- Lightning's ``ddp`` launcher starts ranks 1.. by running the *command line* again
  (``sys.argv``). Inside pytest that command line is pytest's, so the 2-process run must be a
  ``python train.py fit ...`` process of its own; ``ddp_spawn``/``ddp_fork`` from the pytest
  process would pickle or fork the test process instead (and fork after torch's thread pools
  have started is unsafe).
- ``MASTER_PORT``: Lightning uses an inherited ``MASTER_PORT`` as it is, and its launcher
  writes ``MASTER_PORT`` into the environment of the process that launched it, so two runs at
  once (pytest-xdist workers, a developer's shell) could meet on one port. Each run here gets
  a port that was free a moment before (bound to port 0 and released) and is retried once
  with a new port if the rendezvous still finds it taken.
- Cluster variables (``SLURM_*``, ``LOCAL_RANK``, ``WORLD_SIZE``, torchelastic's) would make
  Lightning believe it runs under SLURM or torchrun and not start the second process; they
  are removed from the child's environment. ``OMP_NUM_THREADS=1``: one torch thread per rank
  on the 2 shared cores, as in the in-process reference.
- A hung rank would wait 30 minutes for gloo's timeout: the run is a new process group,
  killed as a whole after ``TIMEOUT`` s.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch
from netmodels import TINY
from torch.utils.data import DistributedSampler

from railseg.errors import RailsegError
from railseg.net.augment import Augment
from railseg.net.data import RailDataModule
from railseg.net.module import RailSegModule

ROOT = Path(__file__).resolve().parents[2]
NET = json.dumps(TINY.model_dump(mode="json", include={"voxel_sizes", "widths", "blocks",
                                                        "point_width", "seed"}))  # fmt: skip
TIMEOUT = 240
CLUSTER_VARS = ("LOCAL_RANK", "NODE_RANK", "GROUP_RANK", "RANK", "WORLD_SIZE", "LOCAL_WORLD_SIZE",
                "MASTER_ADDR", "MASTER_PORT", "PL_GLOBAL_SEED")  # fmt: skip

torch.set_num_threads(1)  # 2 threads on a loaded 2-core machine are far slower


def _keys_and_batches(dm: RailDataModule, rank: int, world: int, epoch: int):
    """The ``(epoch, k)`` keys and batches that rank ``rank`` of ``world`` draws in ``epoch``
    (the trainer as the data module sees it: only its rank and world size)."""
    dm.trainer = SimpleNamespace(global_rank=rank, world_size=world, lightning_module=None)
    dl = dm.train_dataloader()
    dl.sampler.set_epoch(epoch)
    return list(dl.sampler), list(dl)


def _module(tile_dir: Path, samples: int, max_points: int = 1500) -> RailDataModule:
    dm = RailDataModule(train_truth=[str(tile_dir)], samples_per_epoch=samples, seed=5,
                        augment=Augment(max_points=max_points))  # fmt: skip
    dm.setup("fit")
    return dm


@pytest.mark.parametrize("world", [2, 3])
def test_rank_shards_are_disjoint_and_together_the_single_process_epoch(small_tile, world):
    dm = _module(small_tile["dir"], samples=6, max_points=400)
    for epoch in (0, 1):
        single, single_batches = _keys_and_batches(dm, 0, 1, epoch)
        assert sorted(k for _, k in single) == list(range(6)) and {e for e, _ in single} == {epoch}
        shards = [_keys_and_batches(dm, r, world, epoch) for r in range(world)]
        keys = [s[0] for s in shards]
        assert all(len(k) == 6 // world for k in keys)  # every rank takes the same steps
        flat = [k for ks in keys for k in ks]
        assert len(set(flat)) == len(flat) == 6  # disjoint, and no sample left out
        assert set(flat) == set(single)
        for r in range(world):  # rank r, step j: key j*world + r of the one-process epoch
            assert keys[r] == single[r::world]
            assert keys[r] == _keys_and_batches(dm, r, world, epoch)[0]  # deterministic
            # the crops themselves do not depend on the rank that draws them
            for j, batch in enumerate(shards[r][1]):
                want = single_batches[j * world + r]
                torch.testing.assert_close(batch["feats"], want["feats"], rtol=0, atol=0)
                torch.testing.assert_close(batch["labels"], want["labels"], rtol=0, atol=0)
    assert _keys_and_batches(dm, 0, world, 0)[0] != _keys_and_batches(dm, 0, world, 1)[0]
    assert isinstance(dm.train_dataloader().sampler, DistributedSampler)  # Lightning keeps it


def test_an_uneven_epoch_leaves_the_rest_out_instead_of_repeating_it(small_tile):
    dm = _module(small_tile["dir"], samples=7, max_points=400)
    keys, other = (_keys_and_batches(dm, r, 2, 0)[0] for r in (0, 1))
    single = _keys_and_batches(dm, 0, 1, 0)[0]
    assert len(keys) == len(other) == 3 and not set(keys) & set(other)
    assert set(keys) | set(other) == set(single[:6])
    with pytest.raises(RailsegError, match="below the number of processes"):
        _keys_and_batches(_module(small_tile["dir"], samples=1), 0, 2, 0)


def _train_cli():
    spec = importlib.util.spec_from_file_location("railseg_train_cli_ddp", ROOT / "train.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _fit_args(tiles: str, save_dir: Path) -> list[str]:
    return [
        "fit", "--config", str(ROOT / "configs" / "net_als.yaml"), "--trainer.accelerator", "cpu",
        "--trainer.max_epochs", "1", "--trainer.logger.init_args.save_dir", str(save_dir),
        "--trainer.enable_progress_bar", "false", "--model.net", NET,
        "--data.train_truth", f"[{tiles}]", "--data.val_truth", f"[{tiles}]",
        "--data.val_window_m", "30", "--data.samples_per_epoch", "4", "--data.batch_size", "1",
        "--data.augment.max_points", "1500",
    ]  # fmt: skip


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _run_ddp(args: list[str]) -> subprocess.CompletedProcess:
    """``python train.py ARGS`` in a clean environment on a free port (module docstring)."""
    env = {k: v for k, v in os.environ.items()
           if k not in CLUSTER_VARS and not k.startswith(("SLURM_", "TORCHELASTIC_"))}  # fmt: skip
    env.update(OMP_NUM_THREADS="1", MASTER_ADDR="127.0.0.1")
    for attempt in range(2):
        env["MASTER_PORT"] = str(_free_port())
        proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), *args], cwd=ROOT, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)  # fmt: skip
        try:
            out, _ = proc.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # rank 0 and the rank it started
            out, _ = proc.communicate()
            pytest.fail(f"the 2-process run hung for {TIMEOUT} s:\n{out[-3000:]}")
        if proc.returncode == 0 or "address already in use" not in out.lower() or attempt:
            return subprocess.CompletedProcess(proc.args, proc.returncode, out)
    raise AssertionError("unreachable")


def _one_process(tiles: str, save_dir: Path, *extra: str):
    """The reference: one process, batch 1, 2 micro-batches per step (in this process)."""
    args = [*_fit_args(tiles, save_dir), "--trainer.devices", "1"]
    return _train_cli().main([*args, "--trainer.accumulate_grad_batches", "2", *extra])


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_two_processes_give_the_weights_of_one_with_the_same_global_batch(small_tile, tmp_path):
    """One epoch of ``train.py fit --trainer.strategy ddp --trainer.devices 2`` (gloo, batch 1
    per rank, 4 crops: 2 steps of 2 crops) against one process with batch 1 and
    ``accumulate_grad_batches 2`` (2 steps of 2 crops), same seeds: the same global batch,
    the same crops in each step (rank r's step j is the one process's micro-batch 2j + r),
    the same one-cycle schedule (2 steps in both).

    BatchNorm: no SyncBatchNorm. Each rank normalises its own crop, exactly as each
    micro-batch of the one-process run is normalised alone, so the two runs compute the same
    gradients. SyncBatchNorm would normalise over both crops and break the equivalence, buys
    little (one crop is thousands of points, plenty for batch statistics) and does not run on
    CPU anyway (torch 2.13's SyncBatchNorm refuses CPU tensors in training).

    Tolerance: ``atol=1e-6`` on every parameter (``rtol=0``). In exact arithmetic the runs are
    the same, and in float32 too as far as we can see: the one process scales the loss by 1/2
    (a power of two: exact) and adds two gradients; DDP divides each rank's gradient by 2 and
    gloo adds the two (a sum of two terms does not depend on their order). So the expected
    difference is 0, and 0.0 is what was measured. 1e-6 leaves room for a build that reduces
    in another order (a float32 rounding of a gradient, ~1e-7 of it, moves AdamW's
    lr-sized first steps by far less); what the test must catch is far larger: a run that
    sees other crops (data seed 1) ends 0.012 away, and one process with batch 2 instead
    (BatchNorm over both crops, Lovász over their concatenation) 0.012 as well (measured; the
    first is checked below, > 1e-3), and the epoch moves the weights by 0.006 from their start.
    BatchNorm's running statistics are not compared: DDP broadcasts rank 0's buffers before
    every forward, so after the epoch they hold rank 0's crops only (they are used only in
    evaluation, not in the training steps compared here).
    """
    tiles = str(small_tile["dir"])
    t0 = time.perf_counter()
    ddp = _run_ddp([*_fit_args(tiles, tmp_path / "ddp"), "--trainer.strategy", "ddp",
                    "--trainer.devices", "2"])  # fmt: skip
    t_ddp = time.perf_counter() - t0
    assert ddp.returncode == 0, ddp.stdout[-4000:]
    assert "distributed_backend=gloo" in ddp.stdout and "Starting with 2 processes" in ddp.stdout
    (ckpt,) = (tmp_path / "ddp").glob("net_als/version_*/checkpoints/last.ckpt")
    saved = torch.load(ckpt, map_location="cpu", weights_only=False)
    assert saved["global_step"] == 2  # 4 crops over 2 ranks, batch 1

    t0 = time.perf_counter()
    one = _one_process(tiles, tmp_path / "one")
    t_one = time.perf_counter() - t0
    assert one.trainer.global_step == 2
    start = RailSegModule(net=json.loads(NET)).state_dict()  # weights from NetConfig.seed
    params = [n for n, _ in one.model.named_parameters()]
    state = one.model.state_dict()
    worst = max((saved["state_dict"][n] - state[n]).abs().max().item() for n in params)
    moved = max((state[n] - start[n]).abs().max().item() for n in params)
    print(
        f"\n2 processes {t_ddp:.1f} s, 1 process (in-process) {t_one:.1f} s; "
        f"largest weight difference {worst:.3g}, largest move from init {moved:.3g}"
    )
    for n in params:
        torch.testing.assert_close(saved["state_dict"][n], state[n], rtol=0, atol=1e-6, msg=n)
    assert moved > 1e-3
    # the comparison sees which crops were trained on: other crops, other weights
    ostate = _one_process(tiles, tmp_path / "other", "--data.seed", "1").model.state_dict()
    assert max((ostate[n] - state[n]).abs().max().item() for n in params) > 1e-3
