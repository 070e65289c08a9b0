"""The one class map and its code helpers."""

import numpy as np

from railseg import classes as C


def test_table_matches_design():
    assert [(c.index, c.name, c.las_code) for c in C.CLASSES] == [
        (0, "other", 1),
        (1, "rail", 10),
        (2, "contact_wire", 14),
        (3, "catenary_wire", 64),
        (4, "mast", 15),
    ]
    assert C.by_name("mast").las_code == 15


def test_codes_to_indices_and_back():
    codes = np.array([0, 1, 2, 10, 14, 64, 15, 13, 255])
    idx = C.codes_to_indices(codes)
    assert idx.tolist() == [0, 0, 0, 1, 2, 3, 4, 0, 0]
    truth = C.codes_to_indices(codes, truth=True)
    assert truth[0] == C.IGNORE_INDEX and truth[3] == C.RAIL
    back = C.indices_to_codes(idx[1:], original=codes[1:])
    assert back.tolist() == [1, 2, 10, 14, 64, 15, 13, 255]


def test_stale_railway_code_becomes_one():
    out = C.indices_to_codes(np.array([0, 0, 0, 1]), original=np.array([10, 64, 6, 2]))
    assert out.tolist() == [1, 1, 6, 10]


def test_semantic_kitti_pack():
    lab = C.semantic_kitti_join(np.array([10, 15]), np.array([0, 7]))
    sem, inst = C.semantic_kitti_split(lab)
    assert sem.tolist() == [10, 15] and inst.tolist() == [0, 7]
    assert lab.dtype == np.uint32 and lab[1] == (7 << 16) | 15
