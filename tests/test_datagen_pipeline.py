"""The generator end to end: identical output for any worker count, resume after a real SIGKILL,
foam that really occludes (more foam, more occlusion, same amodal masks), ground truth that
survives writing and reading, and provenance that rebuilds the exact image."""
from __future__ import annotations

import sys

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import cache_dir, connect, tiny_config  # noqa: F401
from manifests_fixtures import kill_when_paused

import manifests
from datagen.pipeline import render_recorded, run, scene_samples, tasks


def _samples(path):
    ds = manifests.load(path)
    return [ds[i] for i in range(len(ds))]


def _same(a, b) -> None:
    assert [s.key for s in a] == [s.key for s in b]
    for x, y in zip(a, b):
        for name in ("rgb", "depth", "visible_masks", "amodal_masks", "instance_ids", "K"):
            assert np.array_equal(getattr(x, name), getattr(y, name)), f"{x.key}: {name} differs"
        assert x.meta == y.meta and x.categories == y.categories


@pytest.fixture(scope="module")
def generated(tmp_path_factory, cache_dir):
    """One small foam dataset made with one worker: (config, manifest path)."""
    config = tiny_config(cache_dir, scenes=3, val_fraction=0.5)
    return config, run(config, tmp_path_factory.mktemp("gen") / "one")


def test_any_number_of_workers_gives_the_same_dataset(generated, tmp_path):
    config, one = generated
    two = run(config, tmp_path / "two", workers=2)
    _same(_samples(one), _samples(two))


def test_ground_truth_survives_writing(generated):
    config, path = generated
    ds = manifests.load(path)
    splits = {}
    assert len(ds) == config.scenes * config.views
    for i in range(len(ds)):
        s = ds[i]
        assert not (s.visible_masks & ~s.amodal_masks).any()
        rate = (s.amodal_masks & ~s.visible_masks).sum((1, 2)) / np.maximum(s.amodal_masks.sum((1, 2)), 1)
        np.testing.assert_allclose(s.occluded_rate, rate)
        assert (s.visible_masks.sum((1, 2)) >= config.min_visible_px).all()
        objects = s.meta["scene"]["objects"]
        assert s.instance_ids.tolist() == [k + 1 for k in s.meta["instance_objects"]]
        assert s.categories == [objects[k]["category"] for k in s.meta["instance_objects"]]
        assert np.array_equal(s.K, np.asarray(s.meta["camera"]["K"]))
        assert "foam" not in s.categories
        splits.setdefault(s.meta["scene_index"], set()).add(_split_of(ds, s.key))
    assert all(len(v) == 1 for v in splits.values())


def _split_of(ds, key: str) -> str:
    return next(name for name, keys in ds.manifest["splits"].items() if key in keys)


def _rerender(sample, library):
    """The sample's view rendered again in its scene rebuilt from provenance, with its RGB effects."""
    client = connect()
    try:
        return render_recorded(sample.meta, client, library)
    finally:
        pb.disconnect(client)


def test_provenance_rebuilds_the_exact_image(generated):
    config, path = generated
    sample = next(s for s in _samples(path) if s.meta["scene"]["foam"] is not None)
    frame = _rerender(sample, config.library())
    assert np.array_equal(frame.rgb, sample.rgb)
    assert np.array_equal(frame.depth, sample.depth)


def test_resume_after_sigkill(tmp_path, cache_dir):
    out = tmp_path / "killed"
    args = ["--out", str(out), "--scenes", "4", "--views", "1", "--width", "64", "--height", "48",
            "--shard-scenes", "1", "--objects-per-scene", "3:4", "--cache", str(cache_dir)]
    kill_when_paused([sys.executable, "-m", "amodal", "generate", *args], 2)
    assert sorted(p.name for p in (out / "shards").glob("*.json")) == ["shard-00000.json", "shard-00001.json"]
    assert list((out / "shards").glob(".shard-00002.h5.tmp-*")) and not (out / "manifest.json").exists()
    kept = [(out / "shards" / f"shard-0000{i}.h5").read_bytes() for i in range(2)]
    from amodal.cli import main
    assert main(["generate", *args]) == 0
    assert [(out / "shards" / f"shard-0000{i}.h5").read_bytes() for i in range(2)] == kept
    assert not list((out / "shards").glob(".*tmp*"))
    config = tiny_config(cache_dir, scenes=4, views=1, width=64, height=48, objects_per_scene=(3, 4),
                         foam_depth=(0.0, 0.06))
    fresh = run(config, tmp_path / "fresh")
    _same(_samples(out), _samples(fresh))


def test_more_foam_occludes_more(cache_dir):
    rates = []
    amodal = previous = None
    for depth in (0.0, 0.02, 0.05):
        config = tiny_config(cache_dir, scenes=3, views=1, width=128, height=96, setup="tabletop",
                             objects_per_scene=(4, 6), foam_depth=(depth, depth), min_visible_px=1)
        per_instance = {}
        masks = {}
        for task in tasks(config):
            for sample, _ in scene_samples(config, task):
                for k, i in enumerate(sample.instance_ids):
                    per_instance[(sample.key, int(i))] = sample.occluded_rate[k]
                    masks[(sample.key, int(i))] = sample.amodal_masks[k]
        if amodal is not None:
            for key in set(masks) & set(amodal):
                assert np.array_equal(masks[key], amodal[key]), "foam must not change amodal masks"
            assert all(per_instance[key] >= previous[key] - 1e-12 for key in set(per_instance) & set(previous))
        amodal, previous = masks, per_instance
        rates.append(np.mean(list(per_instance.values())))
    assert rates[0] < rates[1] < rates[2], rates
    assert rates[2] - rates[0] > 0.1, rates


def test_foam_cover_buries_part_of_each_single_object_and_rebuilds(cache_dir):
    config = tiny_config(cache_dir, scenes=6, views=1, width=128, height=96, objects_per_scene=(1, 1),
                         foam_cover=(0.5, 0.5), foam_depth=(0.02, 0.02), min_visible_px=1)
    rates = []
    for task in tasks(config):
        for sample, _ in scene_samples(config, task):
            assert sample.meta["scene"]["foam"]["cover"] == 0.5
            rates += list(sample.occluded_rate)
            last = sample
    assert len(rates) >= 5 and 0.3 < np.median(rates) < 0.7, rates
    assert min(rates) > 0.1, "every object is partly buried"
    assert np.array_equal(_rerender(last, config.library()).rgb, last.rgb)
