"""The foam store: a rebuilt scene's regenerated foam is kept, taken back whole (spheres and
filler) by the next rebuild, and an entry whose spheres are not the recorded ones is regenerated
and replaced, never used."""
from __future__ import annotations

import numpy as np
import pybullet as pb
from datagen_fixtures import cache_dir, connect, library, tiny_config  # noqa: F401

import manifests
from datagen.foam_store import FoamStore
from datagen.pipeline import rebuild_world, run
from datagen.scene import Scene


def _rebuilt(meta: dict, lib, store: FoamStore | None):
    client = connect()
    try:
        scene, _ = rebuild_world(meta, client, lib, foam_visuals=False, foam_store=store)
    finally:
        pb.disconnect(client)
    return scene.foam


def test_kept_foam_is_taken_back_whole_and_a_wrong_entry_is_replaced(cache_dir, tmp_path):
    path = run(tiny_config(cache_dir, scenes=1, views=1), tmp_path / "data", workers=1, show_progress=False)
    meta = manifests.load(path)[0].meta
    lib, store = library(cache_dir), FoamStore(tmp_path / "foam")
    regenerated = _rebuilt(meta, lib, None)
    assert regenerated.filler is not None and len(regenerated.filler[1]), "the fixture's foam has a filler"
    assert not store.fill(meta["scene"], Scene.from_dict(meta["scene"]).foam), "an empty store holds nothing"
    kept = _rebuilt(meta, lib, store)
    entry = store.path(meta["scene"])
    assert entry.is_file() and kept.sphere_digest() == meta["scene"]["foam"]["sphere_sha256"]

    taken = Scene.from_dict(meta["scene"]).foam
    assert store.fill(meta["scene"], taken)
    np.testing.assert_array_equal(taken.spheres, regenerated.spheres)
    for got, want in zip(taken.filler, regenerated.filler):
        np.testing.assert_array_equal(got, want)

    # the filler is not checked: a rebuild that returns a marked filler took the entry
    marked = Scene.from_dict(meta["scene"]).foam
    marked.spheres, marked.filler = regenerated.spheres, (regenerated.filler[0] + 1.0, regenerated.filler[1])
    store.keep(meta["scene"], marked)
    np.testing.assert_array_equal(_rebuilt(meta, lib, store).filler[0], regenerated.filler[0] + 1.0)

    # spheres that are not the recorded ones: regenerated, and the entry replaced
    wrong = Scene.from_dict(meta["scene"]).foam
    wrong.spheres, wrong.filler = regenerated.spheres[1:], regenerated.filler
    store.keep(meta["scene"], wrong)
    again = _rebuilt(meta, lib, store)
    np.testing.assert_array_equal(again.spheres, regenerated.spheres)
    assert store.fill(meta["scene"], Scene.from_dict(meta["scene"]).foam), "the entry is the right one again"

    entry.write_bytes(b"not an npz")
    assert not store.fill(meta["scene"], Scene.from_dict(meta["scene"]).foam), "an unreadable entry is not used"
