"""Seen and unseen object instances: training scenes drawn from one pool, held-out scenes from
the other (or both), each object recording its pool, and the evaluation reporting them apart."""
import numpy as np
import pytest
from datagen_fixtures import cache_dir, tiny_config  # noqa: F401 (fixture)

import manifests
from amodal.evaluation import BASELINES, evaluate
from datagen.assets import SEEN, UNSEEN, VARIANTS, Library
from datagen.pipeline import run


def test_pools_split_every_class_with_more_than_one_mesh(cache_dir):
    lib = Library(cache_dir)
    pools = [lib.pool_of("mug", m) for m in lib.options("mug")]
    assert pools.count(UNSEEN) == VARIANTS // 4 and pools[-1] == UNSEEN and pools[0] == SEEN
    assert lib.pool_of("duck", lib.options("duck")[0]) == SEEN          # one mesh: nothing to hold out
    rng = np.random.default_rng(0)
    drawn = {lib.sample("mug", rng, UNSEEN).mesh_id for _ in range(50)}
    assert drawn <= {m for m in lib.options("mug") if lib.pool_of("mug", m) == UNSEEN} and len(drawn) > 5
    # drawing from every mesh is the old draw: same generator state, same mesh
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    assert lib.sample("mug", a).mesh_id == lib.options("mug")[int(b.integers(VARIANTS))]


@pytest.mark.parametrize("pool", [SEEN, "mixed"])
def test_generated_objects_record_their_pool(tmp_path, cache_dir, pool):
    config = tiny_config(cache_dir, scenes=3, views=1, objects_per_scene=(3, 4), instances=pool, val_fraction=0.0)
    manifest = run(config, tmp_path / "data", show_progress=False)
    ds = manifests.load(manifest)
    lib = Library(cache_dir)
    found = set()
    for key in ds.keys:
        for placed in ds.get(key).meta["scene"]["objects"]:
            assert placed["instance_pool"] == lib.pool_of(placed["category"], placed["mesh_id"])
            found.add(placed["instance_pool"])
    report = evaluate(manifest, BASELINES["visible"])
    if pool == SEEN:
        assert found == {SEEN} and report["by_pool"] is None
    else:
        assert found == {SEEN, UNSEEN}
        rows = report["per_instance"]
        assert report["by_pool"]["unseen"]["instances"] == sum(r["pool"] == UNSEEN for r in rows) > 0
        assert report["by_pool"]["seen"]["instances"] + report["by_pool"]["unseen"]["instances"] == len(rows)


def test_unknown_pool_is_refused(cache_dir):
    from manifests.errors import ConfigError
    with pytest.raises(ConfigError, match="instances"):
        tiny_config(cache_dir, instances="novel").validate()
