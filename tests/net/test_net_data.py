"""The training data: readers, pseudo-label weighting, seeded augmentations and batches."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import railseg.classical
from railseg.classes import IGNORE_INDEX, MAST, OTHER, RAIL
from railseg.errors import InputError, RailsegError
from railseg.net.augment import Augment, augment
from railseg.net.batches import Collate, CropDataset, window_index
from railseg.net.config import PRESETS
from railseg.net.data import RailDataModule, read_als_pseudo, read_scan_pseudo
from railseg.net.sources import Cloud, confidence_labels, read_als_truth, read_scan_truth

torch.set_num_threads(1)


def _cloud(n: int = 5000, seed: int = 0) -> Cloud:
    rng = np.random.default_rng(seed)
    xyz = np.column_stack([rng.uniform(0, 100, (n, 2)), rng.uniform(0, 8, n)]).astype(np.float32)
    return Cloud("c", xyz, np.arange(n, dtype=np.float32), (np.arange(n) % 3 + 1).astype(np.uint8),
                 np.full(n, 3, np.uint8), (np.arange(n) % 5).astype(np.uint8),
                 (np.arange(n) / n).astype(np.float32))  # fmt: skip


@pytest.mark.parametrize("crop", ["square", "range", "none"])
def test_augmentations_keep_every_column_aligned(crop):
    cloud = _cloud()
    aug = Augment(crop=crop, crop_min=30, crop_max=50, jitter=0.0, intensity_gain=0.0,
                  max_points=800, dropout=0.3, density_min=0.4)  # fmt: skip
    out, idx = augment(cloud, np.random.default_rng(5), aug)
    assert 0 < len(out) == len(idx) <= 800 and len(np.unique(idx)) == len(idx)
    for col in ("labels", "weights", "intensity", "return_number", "number_of_returns"):
        np.testing.assert_array_equal(getattr(out, col), getattr(cloud, col)[idx])
    # a similarity transform: every pairwise distance scaled by one factor
    d_in = np.linalg.norm(cloud.xyz[idx[1:]] - cloud.xyz[idx[0]], axis=1)
    d_out = np.linalg.norm(out.xyz[1:] - out.xyz[0], axis=1)
    ratio = d_out / d_in
    assert np.allclose(ratio, ratio[0], rtol=1e-4) and 0.95 <= ratio[0] <= 1.05
    if crop == "range":
        assert np.hypot(*cloud.xyz[idx, :2].T).max() < 50


def test_same_seed_same_crops_new_epoch_new_crops():
    cloud = _cloud()
    a = [augment(cloud, np.random.default_rng([1, e, 0]), Augment(max_points=500))[1]
         for e in (0, 0, 1)]  # fmt: skip
    np.testing.assert_array_equal(a[0], a[1])
    assert not np.array_equal(a[0], a[2])


def test_confidence_below_the_threshold_is_ignored_and_weights_are_the_confidence():
    probs = np.array([[0.9, 0.1, 0, 0, 0], [0.3, 0.7, 0, 0, 0], [0.6, 0.4, 0, 0, 0],
                      [0.55, 0, 0, 0, 0.45]], np.float32)  # fmt: skip
    labels, w = confidence_labels(np.array([0, 1, 1, 4]), probs, min_confidence=0.5)
    np.testing.assert_array_equal(labels, [OTHER, RAIL, IGNORE_INDEX, IGNORE_INDEX])
    np.testing.assert_allclose(w, [0.9, 0.7, 0.0, 0.0])


def test_als_pseudo_labels_come_from_the_teacher(small_tile, monkeypatch):
    n = len(small_tile["xyz"])
    conf = np.linspace(0.0, 1.0, n, dtype=np.float32)
    idx = (np.arange(n) % 5).astype(np.uint8)

    def teacher(xyz, codes, cfg):
        probs = np.zeros((len(xyz), 5), np.float32)
        probs[np.arange(len(xyz)), idx] = conf
        return idx, probs

    monkeypatch.setattr(railseg.classical, "classify", teacher)
    cloud = read_als_pseudo(small_tile["input"], min_confidence=0.4)
    low = conf < 0.4
    assert (cloud.labels[low] == IGNORE_INDEX).all() and (cloud.weights[low] == 0).all()
    np.testing.assert_array_equal(cloud.labels[~low], idx[~low])
    np.testing.assert_allclose(cloud.weights[~low], conf[~low])


def _write_scan(trip, k: int, pts: np.ndarray, codes: np.ndarray | None) -> None:
    (trip / "velodyne").mkdir(parents=True, exist_ok=True)
    pts.astype(np.float32).tofile(trip / "velodyne" / f"{k:06d}.bin")
    if codes is not None:
        (trip / "labels").mkdir(exist_ok=True)
        codes.astype(np.uint32).tofile(trip / "labels" / f"{k:06d}.label")


def _pole_scan(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ground = np.column_stack([rng.uniform(2, 40, 3000), rng.uniform(-15, 15, 3000),
                              rng.normal(-1.8, 0.02, 3000), rng.uniform(0, 1, 3000)])  # fmt: skip
    z = np.linspace(-1.7, 5.0, 120)
    pole = np.column_stack([np.full(120, 12.0), np.full(120, 4.0), z, np.full(120, 0.5)])
    pole[:, :2] += rng.normal(0, 0.03, (120, 2))
    return np.vstack([ground, pole])


def test_scan_truth_pseudo_and_bad_scans(tmp_path):
    pts = _pole_scan()
    codes = np.r_[np.full(3000, 2), np.full(120, 15)] | (np.r_[np.zeros(3000), np.full(120, 3)]
                                                        .astype(np.uint32) << 16)  # fmt: skip
    _write_scan(tmp_path / "trip", 0, pts, codes)
    truth = read_scan_truth(tmp_path / "trip" / "velodyne" / "000000.bin")
    assert (truth.labels[3000:] == MAST).all() and (truth.labels[:3000] == OTHER).all()
    assert truth.return_number is None  # inference passes None for scans too
    pseudo = read_scan_pseudo(tmp_path / "trip" / "velodyne" / "000000.bin", 0.5, 1.0)
    assert (pseudo.labels[3000:] == MAST).mean() > 0.8
    assert set(np.unique(pseudo.labels)) <= {OTHER, MAST, IGNORE_INDEX}
    _write_scan(tmp_path / "trip", 1, np.zeros((0, 4)), np.zeros(0))
    with pytest.raises(InputError, match="zero points"):
        read_scan_truth(tmp_path / "trip" / "velodyne" / "000001.bin")
    _write_scan(tmp_path / "trip", 2, pts, codes[:10])
    with pytest.raises(InputError, match="10 labels"):
        read_scan_truth(tmp_path / "trip" / "velodyne" / "000002.bin")


def test_no_training_data_is_one_error(tmp_path):
    with pytest.raises(RailsegError, match="no training data"):
        RailDataModule(train_truth=[str(tmp_path)]).setup("fit")
    with pytest.raises(InputError, match="not a folder"):
        RailDataModule(train_truth=[str(tmp_path / "missing")]).setup("fit")


def test_data_module_batches_are_seeded_and_samples_never_share_a_voxel(small_tile):
    def batches(seed: int, epoch: int) -> list[dict]:
        dm = RailDataModule(train_truth=[str(small_tile["dir"])], samples_per_epoch=2,
                            batch_size=2, seed=seed, augment=Augment(max_points=1500))  # fmt: skip
        dm.setup("fit")
        dl = dm.train_dataloader()
        dl.sampler.set_epoch(epoch)
        return list(dl)

    a, b, c = batches(0, 0), batches(0, 0), batches(0, 1)
    torch.testing.assert_close(a[0]["feats"], b[0]["feats"], rtol=0, atol=0)
    assert not torch.equal(a[0]["feats"], c[0]["feats"])
    assert not torch.equal(a[0]["feats"], batches(1, 0)[0]["feats"])
    batch = a[0]
    n0 = int(batch["sizes"][0])
    owner = (torch.arange(len(batch["feats"])) >= n0).long()
    t = batch["tables"]
    for s in range(4):
        p2v = t[f"p2v_{s}"]
        vox_owner = torch.full((int(p2v.max()) + 2,), -1)  # the last entry: pad
        vox_owner[p2v] = owner
        assert (vox_owner[p2v] == owner).all()  # no voxel holds both samples
        if f"nbr_{s}" in t:  # scales that convolve: no neighbour across samples
            nb = vox_owner[t[f"nbr_{s}"]]
            assert ((nb == vox_owner[:-1, None]) | (nb == -1)).all()


def test_validation_windows_cover_every_point_once(small_tile):
    cloud = read_als_truth(small_tile["truth"])
    parts = window_index(cloud.xyz, 25.0)
    np.testing.assert_array_equal(np.sort(np.concatenate(parts)), np.arange(len(cloud)))
    dm = RailDataModule(val_truth=[str(small_tile["dir"])], val_window_m=25.0)
    dm.setup("validate")
    sizes = [len(b["labels"]) for b in dm.val_dataloader()]
    assert sum(sizes) == len(cloud) and len(sizes) == len(parts)
    assert isinstance(dm.collate(), Collate)


def test_list_scans_reads_a_trip_or_a_folder_of_trips(tmp_path):
    from railseg.net.sources import list_scans

    for trip, n in (("trip_1", 2), ("trip_0", 1)):
        (tmp_path / trip / "velodyne").mkdir(parents=True)
        for k in range(n):
            (tmp_path / trip / "velodyne" / f"{k:06d}.bin").write_bytes(b"")
    assert [p.parent.parent.name + "/" + p.name for p in list_scans(tmp_path)] == [
        "trip_0/000000.bin", "trip_1/000000.bin", "trip_1/000001.bin"]  # fmt: skip
    assert len(list_scans(tmp_path / "trip_1")) == 2
    with pytest.raises(InputError, match="nor a folder of trips"):
        list_scans(tmp_path / "trip_0" / "velodyne")


@pytest.mark.parametrize(("n_clouds", "samples"), [(80, 32), (7, 40), (5, 5)])
def test_every_cloud_is_drawn_whatever_the_samples_per_epoch(n_clouds, samples):
    """The bug this guards: the k-th sample took the k-th cloud, so clouds past
    ``samples_per_epoch`` were never trained on (64 ALS tiles, 32 used)."""
    ds = CropDataset(
        [_cloud(10, i) for i in range(n_clouds)], Augment(), PRESETS["als"], 0, samples
    )
    epochs = -(-n_clouds // samples)  # every cloud once in this many epochs
    drawn = [ds.cloud_index(e, k) for e in range(epochs) for k in range(samples)]
    assert set(drawn) == set(range(n_clouds))
    counts = np.bincount(drawn, minlength=n_clouds)
    assert counts.max() - counts.min() <= 1  # taken round, not at random
    again = CropDataset(
        [_cloud(10, i) for i in range(n_clouds)], Augment(), PRESETS["als"], 0, samples
    )
    assert [again.cloud_index(e, k) for e in range(epochs) for k in range(samples)] == drawn


def test_survey_conventions_change_per_crop_and_class():
    """class_intensity scales each class by one factor; returns_single and returns_drop give
    another survey's numbering (1 of 1, or none); neither touches the geometry or labels."""
    cloud = _cloud()
    cloud.intensity = np.full(len(cloud), 0.2, np.float32)
    aug = Augment(crop="none", jitter=0.0, intensity_gain=0.0, dropout=0.0, density_min=1.0,
                  rotate_deg=0.0, flip=False, scale_min=1.0, scale_max=1.0, max_points=0,
                  class_intensity=0.7, returns_single=0.5, returns_drop=0.5)  # fmt: skip
    seen = set()
    for seed in range(12):
        out, idx = augment(cloud, np.random.default_rng(seed), aug)
        assert np.array_equal(out.labels, cloud.labels[idx])
        per_class = [np.unique(out.intensity[out.labels == k]) for k in np.unique(out.labels)]
        assert all(len(u) == 1 and 0.2 * np.exp(-0.7) <= u[0] <= 0.2 * np.exp(0.7) + 1e-6
                   for u in per_class)  # fmt: skip
        if out.return_number is None:
            seen.add("none")
            assert out.number_of_returns is None
        else:
            assert (out.return_number == 1).all() and (out.number_of_returns == 1).all()
            seen.add("single")
    assert seen == {"none", "single"}
    plain, idx = augment(cloud, np.random.default_rng(0), Augment(crop="none"))
    assert np.array_equal(plain.return_number, cloud.return_number[idx])  # off by default


def test_class_intensity_can_be_kept_to_some_classes():
    """With class_intensity_classes only those classes' intensities change; the others keep
    theirs, and the draw is the same as for every class (seeded runs stay comparable)."""
    cloud = _cloud()
    cloud.intensity = np.full(len(cloud), 0.2, np.float32)
    kw = dict(crop="none", jitter=0.0, intensity_gain=0.0, dropout=0.0, density_min=1.0,
              rotate_deg=0.0, flip=False, scale_min=1.0, scale_max=1.0, max_points=0,
              class_intensity=0.7)  # fmt: skip
    mast = int(np.unique(cloud.labels).max())
    for seed in range(5):
        every, _ = augment(cloud, np.random.default_rng(seed), Augment(**kw))
        some, _ = augment(
            cloud, np.random.default_rng(seed), Augment(**kw, class_intensity_classes=(mast,))
        )
        on = some.labels == mast
        assert np.array_equal(some.intensity[on], every.intensity[on])
        assert np.all(some.intensity[~on] == np.float32(0.2))
        assert not np.allclose(some.intensity[on], 0.2)
