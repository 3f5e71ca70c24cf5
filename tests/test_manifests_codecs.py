"""The shard codecs' fast paths against their plain definitions: crops, label maps, depth counts, RLE."""
import h5py
import numpy as np
import pytest
from manifests_fixtures import random_sample
from pycocotools import mask as mask_utils

import manifests
from manifests import codecs
from manifests.errors import InputError
from manifests.sample import mask_areas, mask_boxes, occluded_rates
from manifests.shard import _label_map, write_sample


def plain_crop(mask: np.ndarray) -> list[int]:
    """``[x, y, w, h]`` straight from np.nonzero: the definition mask_crops must match."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return [0, 0, 0, 0]
    return [xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1]


def mask_stack(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Random blobs plus the edge cases: empty, one pixel, each border, the full image."""
    masks = [rng.random((h, w)) < rng.uniform(0.001, 0.3) for _ in range(6)]
    masks += [np.zeros((h, w), bool) for _ in range(6)]
    y, x = int(rng.integers(h)), int(rng.integers(w))
    masks[7][y, x] = True  # one pixel
    masks[8][:, 0] = masks[8][0, :] = True  # top-left borders
    masks[9][-1, -1] = True  # bottom-right corner
    masks[10][:, -1] = True  # right border column
    masks[11][:] = True
    return np.stack(masks)


@pytest.mark.parametrize("h, w", [(48, 64), (37, 53), (1, 9), (9, 1), (480, 640)])
def test_mask_crops_equal_the_nonzero_definition_in_any_layout(h, w):
    rng = np.random.default_rng(h * 1000 + w)
    masks = mask_stack(rng, h, w)
    expected = np.array([plain_crop(m) for m in masks])
    column_major = np.asfortranarray(masks.transpose(1, 2, 0)).transpose(2, 0, 1)  # pycocotools' layout
    strided = np.zeros((len(masks), 2 * h, 2 * w), bool)
    strided[:, ::2, ::2] = masks
    for layout in (masks, column_major, strided[:, ::2, ::2]):
        crops = codecs.mask_crops(layout)
        assert crops.dtype == np.int32
        np.testing.assert_array_equal(crops, expected)
    boxes = np.array([[x, y, bw - 1, bh - 1] if bw else [0, 0, 0, 0] for x, y, bw, bh in expected], float)
    np.testing.assert_array_equal(mask_boxes(column_major), boxes)
    np.testing.assert_array_equal(codecs.mask_crops(masks[:0]), np.zeros((0, 4)))


def test_areas_and_rates_within_crops_equal_the_full_count():
    rng = np.random.default_rng(3)
    amodal = mask_stack(rng, 37, 53)
    visible = amodal & (rng.random(amodal.shape) < 0.6)
    visible[5] = rng.random((37, 53)) < 0.2  # visible pixels outside an (empty) amodal mask
    crops = codecs.mask_crops(amodal)
    full = np.array([m.sum() for m in amodal])
    np.testing.assert_array_equal(mask_areas(amodal, crops), full)
    hidden = np.array([(a & ~v).sum() for a, v in zip(amodal, visible)])
    np.testing.assert_array_equal(occluded_rates(visible, amodal), np.where(full > 0, hidden / np.maximum(full, 1), 0))


def test_label_map_is_the_masks_or_none_when_any_pixel_overlaps():
    rng = np.random.default_rng(4)
    s = random_sample(rng, n=6, h=37, w=53)
    ids = s.instance_ids
    labels = _label_map(s.visible_masks, ids, codecs.mask_crops(s.visible_masks))
    expected = np.zeros((37, 53), np.uint16)
    for m, i in zip(s.visible_masks, ids):
        expected[m] = i
    np.testing.assert_array_equal(labels, expected)
    touching = s.visible_masks.copy()
    y, x = np.argwhere(touching[0])[0]
    touching[3, y, x] = True  # one shared pixel
    assert _label_map(touching, ids, codecs.mask_crops(touching)) is None
    assert _label_map(s.visible_masks, np.array([1, 2, 3, 4, 5, 70000]), codecs.mask_crops(s.visible_masks)) is None


@pytest.mark.parametrize("scale", [1e-3, 1e-4, 0.1, 1 / 3, 2.5e-5])
def test_depth_counts_are_exact_or_refused(scale):
    rng = np.random.default_rng(5)
    counts = rng.integers(0, 65536, (40, 50)).astype(np.uint16)
    counts[0, :3] = 0, 1, 65535
    depth = codecs.counts_to_depth(counts, scale)
    np.testing.assert_array_equal(codecs.depth_to_counts(depth, scale), counts)
    nudged = depth.copy()
    nudged[5, 5] = np.nextafter(nudged[5, 5], np.float32(np.inf))
    assert codecs.depth_to_counts(nudged, scale) is None
    assert codecs.depth_to_counts(-depth - np.float32(scale), scale) is None
    assert codecs.depth_to_counts(depth * np.float32(2), scale) is None  # 2 x 65535 counts


def test_depth_beyond_uint16_or_not_finite_is_refused():
    assert codecs.depth_to_counts(np.full((2, 2), 65536e-3, np.float32), 1e-3) is None
    with np.errstate(invalid="ignore"):
        assert codecs.depth_to_counts(np.array([[0.5, np.nan]], np.float32), 1e-3) is None


def test_batched_rle_decode_equals_one_by_one_and_names_a_bad_rle():
    rng = np.random.default_rng(6)
    masks = mask_stack(rng, 37, 53)
    rles = [codecs.coco_rle(r, 37, 53, "x") for r in codecs.encode_coco_rle(masks)]
    decoded = codecs.decode_coco_rles(rles, 37, 53, [f"rle {k}" for k in range(len(rles))])
    assert decoded.dtype == bool and decoded.shape == masks.shape
    np.testing.assert_array_equal(decoded, masks)
    for rle, mask in zip(rles, masks):
        np.testing.assert_array_equal(mask_utils.decode(rle).astype(bool), mask)
    assert codecs.decode_coco_rles([], 37, 53, []).shape == (0, 37, 53)
    bad = list(rles)
    bad[4] = {"size": [37, 53], "counts": rles[4]["counts"] + b"zz"}
    with pytest.raises(InputError, match=r"^rle 4: undecodable RLE"):
        codecs.decode_coco_rles(bad, 37, 53, [f"rle {k}" for k in range(len(rles))])
    with pytest.raises(InputError, match=r"^y: RLE size \[37, 52\] differs from the image size \[37, 53\]"):
        codecs.coco_rle({"size": [37, 52], "counts": "0"}, 37, 53, "y")


def test_column_major_masks_are_written_byte_for_byte_like_row_major(tmp_path):
    rng = np.random.default_rng(7)
    s = random_sample(rng, n=7, h=37, w=53, key="a")
    t = random_sample(np.random.default_rng(7), n=7, h=37, w=53, key="a")
    for name in ("visible_masks", "amodal_masks"):
        setattr(t, name, np.asfortranarray(getattr(t, name).transpose(1, 2, 0)).transpose(2, 0, 1))
    assert not t.amodal_masks[0].flags.c_contiguous
    stored = []
    for k, sample in enumerate((s, t)):
        with h5py.File(tmp_path / f"{k}.h5", "w") as f:
            write_sample(f.create_group("images"), sample)
        with h5py.File(tmp_path / f"{k}.h5") as f:
            g = f["images/a"]
            stored.append({name: g[name][()] for name in g})
    assert stored[0].keys() == stored[1].keys()
    for name in stored[0]:
        np.testing.assert_array_equal(stored[0][name], stored[1][name])
    with manifests.Writer(tmp_path / "ds", name="t", producer={}) as w:
        w.add(t)
    np.testing.assert_array_equal(manifests.load(tmp_path / "ds")[0].amodal_masks, s.amodal_masks)


def test_rle_runs_are_those_of_the_mask_and_short_or_garbled_counts_are_refused():
    rng = np.random.default_rng(8)
    for _ in range(50):
        h, w = (int(v) for v in rng.integers(1, 60, 2))
        mask = rng.random((h, w)) < rng.random()
        flat = mask.ravel(order="F")
        runs = np.diff(np.r_[0, np.flatnonzero(np.diff(flat)) + 1, flat.size])
        runs = np.r_[0, runs] if flat[0] else runs
        counts = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))["counts"]
        np.testing.assert_array_equal(codecs.rle_runs(counts), runs)
    assert codecs.rle_runs(b"") is not None and codecs.rle_runs(b"").size == 0
    assert codecs.rle_runs(b"0zz") is None, "characters outside the alphabet"
    assert codecs.rle_runs(b"1P") is None, "last group promises another"
    short = mask_utils.encode(np.asfortranarray(np.ones((37, 52), np.uint8)))["counts"].decode()
    with pytest.raises(InputError, match=r"^y: RLE runs cover 1924 pixels, the image has 1961$"):
        codecs.coco_rle({"size": [37, 53], "counts": short}, 37, 53, "y")
    with pytest.raises(InputError, match=r"^y: RLE runs cover 5 pixels"):
        codecs.coco_rle({"size": [37, 53], "counts": [2, 3]}, 37, 53, "y")
    with pytest.raises(InputError, match=r"^y: undecodable RLE"):
        codecs.coco_rle({"size": [37, 53], "counts": [1961, -1, 1]}, 37, 53, "y")
