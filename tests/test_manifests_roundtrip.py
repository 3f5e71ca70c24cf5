"""Round trip of samples through real HDF5 shards: masks bit-exact, depth exact, tables kept."""
import numpy as np
import pytest
from manifests_fixtures import random_sample

import manifests
from manifests.errors import InputError
from manifests.sample import mask_boxes


def assert_same(a: manifests.Sample, b: manifests.Sample) -> None:
    np.testing.assert_array_equal(a.rgb, b.rgb)
    assert b.depth.dtype == np.float32
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.visible_masks, b.visible_masks)
    np.testing.assert_array_equal(a.amodal_masks, b.amodal_masks)
    np.testing.assert_array_equal(a.instance_ids, b.instance_ids)
    np.testing.assert_array_equal(a.visible_boxes, b.visible_boxes)
    np.testing.assert_array_equal(a.amodal_boxes, b.amodal_boxes)
    np.testing.assert_array_equal(a.occluded_rate, b.occluded_rate)
    np.testing.assert_array_equal(a.occluded, b.occluded)
    np.testing.assert_array_equal(a.visible_areas, b.visible_areas)
    assert a.categories == b.categories and a.meta == b.meta
    if a.K is None:
        assert b.K is None
    else:
        np.testing.assert_array_equal(a.K, b.K)


@pytest.mark.parametrize("kind", ["disjoint", "overlapping", "uint16-depth", "no-K", "no-instances"])
def test_round_trip_random_samples(tmp_path, kind):
    rng = np.random.default_rng(hash(kind) % 2**32)
    samples = [random_sample(rng, n=0 if kind == "no-instances" else int(rng.integers(1, 8)),
                             overlapping=kind == "overlapping",
                             depth_scale=1e-4 if kind == "uint16-depth" else None,
                             with_k=kind != "no-K") for _ in range(5)]
    with manifests.Writer(tmp_path, name="rt", producer={"tool": "test"}, shard_size=2) as w:
        for i, s in enumerate(samples):
            w.add(s, split="train" if i < 3 else "val")
    ds = manifests.load(tmp_path / "manifest.json")
    assert len(ds) == 5 and len(manifests.load(tmp_path, split="val")) == 2
    for a, i in zip(samples, range(5)):
        assert_same(a, ds[i])
        table = ds.instances(i)
        assert len(table) == len(a)
        np.testing.assert_array_equal(table["id"], a.instance_ids)
        np.testing.assert_array_equal(table["visible_area"], a.visible_areas)
        np.testing.assert_array_equal(table["amodal_area"], a.amodal_areas)
        np.testing.assert_array_equal(table["occluded_rate"], a.occluded_rate)


def test_writer_leaves_the_callers_sample_as_it_was(tmp_path):
    sample = random_sample(np.random.default_rng(7), n=2)
    assert sample.key is None
    with manifests.Writer(tmp_path, name="keys", producer={"tool": "test"}) as w:
        key = w.add(sample)
    assert sample.key is None and manifests.load(tmp_path).keys == [key]


def test_storage_choice_per_image(tmp_path):
    import h5py
    rng = np.random.default_rng(1)
    with manifests.Writer(tmp_path, name="c", producer={}) as w:
        w.add(random_sample(rng, key="dis"))
        w.add(random_sample(rng, key="ovl", overlapping=True))
        w.add(random_sample(rng, key="u16", depth_scale=1e-3))
    with h5py.File(tmp_path / "shards/shard-00000.h5") as f:
        assert "visible_labels" in f["images/dis"] and "visible_rle" not in f["images/dis"]
        assert "visible_rle" in f["images/ovl"] and "visible_labels" not in f["images/ovl"]
        assert f["images/u16/depth"].dtype == np.uint16 and f["images/u16/depth"].attrs["scale"] == 1e-3
        assert f["images/dis/depth"].dtype == np.float32
        assert f["images/dis/rgb"].chunks == (48, 64, 3)


def test_depth_scale_that_is_not_exact_falls_back_to_float(tmp_path):
    rng = np.random.default_rng(2)
    s = random_sample(rng)
    s.depth_scale = 1e-3  # depth is random float metres, not whole millimetres
    with manifests.Writer(tmp_path, name="f", producer={}) as w:
        w.add(s)
    np.testing.assert_array_equal(manifests.load(tmp_path)[0].depth, s.depth)


def test_derived_fields_follow_the_uoais_conventions():
    masks = np.zeros((2, 10, 12), bool)
    masks[0, 2:5, 3:9] = True  # rows 2..4, cols 3..8
    amodal = masks.copy()
    amodal[0, 2:8, 3:9] = True
    s = manifests.Sample(rgb=np.zeros((10, 12, 3), np.uint8), depth=np.zeros((10, 12), np.float32),
                         visible_masks=masks, amodal_masks=amodal)
    np.testing.assert_array_equal(s.visible_boxes, [[3, 2, 5, 2], [0, 0, 0, 0]])
    np.testing.assert_array_equal(s.amodal_boxes[0], [3, 2, 5, 5])
    np.testing.assert_allclose(s.occluded_rate, [18 / 36, 0])
    np.testing.assert_array_equal(s.occluded, [True, False])
    np.testing.assert_array_equal(s.instance_ids, [1, 2])
    np.testing.assert_array_equal(mask_boxes(masks[:0]), np.zeros((0, 4)))


@pytest.mark.parametrize("change, message", [
    (dict(rgb=np.zeros((4, 5, 3), np.float32)), "Sample.rgb"),
    (dict(depth=np.zeros((4, 5), np.float64)), "Sample.depth"),
    (dict(visible_masks=np.zeros((1, 4, 6), bool)), "Sample.visible_masks"),
    (dict(instance_ids=[0]), "instance_ids"),
    (dict(K=np.eye(2)), "Sample.K"),
    (dict(key="a/b"), "Sample.key"),
    (dict(categories=["a", "b"]), "Sample.categories"),
])
def test_bad_samples_are_rejected_with_a_clear_error(change, message):
    args = dict(rgb=np.zeros((4, 5, 3), np.uint8), depth=np.zeros((4, 5), np.float32),
                visible_masks=np.zeros((1, 4, 5), bool), amodal_masks=np.zeros((1, 4, 5), bool))
    args.update(change)
    with pytest.raises(InputError, match=message):
        manifests.Sample(**args)


def test_unknown_split_and_duplicate_keys(tmp_path):
    rng = np.random.default_rng(3)
    with manifests.Writer(tmp_path / "a", name="a", producer={}) as w:
        w.add(random_sample(rng, key="x"), split="train")
        with pytest.raises(InputError, match="duplicate image key 'x'"):
            w.add(random_sample(rng, key="x"))
    with pytest.raises(InputError, match="no split 'test'.*train"):
        manifests.load(tmp_path / "a", split="test")


def test_crash_inside_writer_leaves_no_manifest(tmp_path):
    rng = np.random.default_rng(4)
    with pytest.raises(RuntimeError):
        with manifests.Writer(tmp_path, name="crash", producer={}, shard_size=2) as w:
            for _ in range(3):
                w.add(random_sample(rng))
            raise RuntimeError("boom")
    assert not (tmp_path / "manifest.json").exists()
    assert sorted(p.name for p in (tmp_path / "shards").iterdir()) == ["shard-00000.h5", "shard-00000.json"]
