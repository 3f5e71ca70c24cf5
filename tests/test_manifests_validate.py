"""`validate` catches corruption, truncation and broken mask rules, naming shard and image."""
import json
import shutil

import h5py
import numpy as np
import pytest
from manifests_fixtures import random_sample

import manifests
from manifests.validate import validate


@pytest.fixture()
def dataset(tmp_path):
    rng = np.random.default_rng(0)
    with manifests.Writer(tmp_path / "d", name="v", producer={"tool": "test"}, shard_size=3) as w:
        for i in range(6):
            w.add(random_sample(rng, key=f"im{i}"), split="train")
    return tmp_path / "d"


def test_a_fresh_dataset_is_valid(dataset):
    assert validate(dataset, show_progress=False) == []


def test_flipped_byte_is_detected(dataset):
    shard = dataset / "shards/shard-00001.h5"
    data = bytearray(shard.read_bytes())
    data[len(data) // 2] ^= 0x01
    shard.write_bytes(bytes(data))
    faults = validate(dataset, show_progress=False)
    assert [str(f) for f in faults] == ["shards/shard-00001.h5: sha256 differs from the manifest (corrupted)"]


def test_truncation_and_missing_shard_are_detected(dataset):
    shard = dataset / "shards/shard-00000.h5"
    shard.write_bytes(shard.read_bytes()[:1000])
    (dataset / "shards/shard-00001.h5").unlink()
    faults = [str(f) for f in validate(dataset, show_progress=False)]
    assert faults[0].startswith("shards/shard-00000.h5: size 1000 bytes")
    assert faults[1] == "shards/shard-00001.h5: shard file missing"


def rewrite_with_checksum(dataset, edit):
    """Edit a shard in place, then update the manifest's checksum so only the content check can fail."""
    shard = dataset / "shards/shard-00000.h5"
    with h5py.File(shard, "r+") as f:
        edit(f)
    m = json.loads((dataset / "manifest.json").read_text())
    from manifests.shard import sha256_file
    m["shards"][0].update(sha256=sha256_file(shard), bytes=shard.stat().st_size)
    (dataset / "manifest.json").write_text(json.dumps(m))


def test_visible_outside_amodal_names_the_image(dataset):
    def edit(f):
        g = f["images/im1"]
        labels = g["visible_labels"][()]
        labels[0, :] = g["instances"][0]["id"]
        del g["visible_labels"]
        g.create_dataset("visible_labels", data=labels)
    rewrite_with_checksum(dataset, edit)
    faults = [str(f) for f in validate(dataset, show_progress=False)]
    assert any(f.startswith("shards/shard-00000.h5 [im1]: stored areas differ") for f in faults)
    assert any("[im1]: instance" in f and "visible pixels outside the amodal mask" in f for f in faults)


def test_wrong_dtype_and_missing_dataset(dataset):
    def edit(f):
        del f["images/im0/amodal_rle"]
        rgb = f["images/im2/rgb"][()]
        del f["images/im2/rgb"]
        f["images/im2"].create_dataset("rgb", data=rgb.astype(np.uint16))
    rewrite_with_checksum(dataset, edit)
    faults = [str(f) for f in validate(dataset, show_progress=False)]
    assert "shards/shard-00000.h5 [im0]: missing dataset 'amodal_rle'" in faults
    assert any(f.startswith("shards/shard-00000.h5 [im2]: rgb: expected (48, 64, 3) uint8") for f in faults)


def test_split_naming_unknown_image(dataset):
    m = json.loads((dataset / "manifest.json").read_text())
    m["splits"]["val"] = ["ghost"]
    (dataset / "manifest.json").write_text(json.dumps(m))
    assert [str(f) for f in validate(dataset, show_progress=False)] == [
        "manifest.json [ghost]: split 'val' names an image no shard holds"]


def test_tolerance_from_producer_rules(tmp_path):
    rng = np.random.default_rng(5)
    s = random_sample(rng, n=1)
    vis = s.amodal_masks.copy()
    vis[0, 0, 0] = True  # one visible pixel outside the amodal mask
    s2 = manifests.Sample(rgb=s.rgb, depth=s.depth, visible_masks=vis, amodal_masks=s.amodal_masks)
    for tol, n_faults in ((0.0, 1), (0.5, 0)):
        out = tmp_path / str(tol)
        with manifests.Writer(out, name="t", producer={"rules": {"max_visible_outside_amodal": tol}}) as w:
            w.add(s2)
        assert len(validate(out, show_progress=False)) == n_faults


def test_broken_manifest_json(dataset):
    (dataset / "manifest.json").write_text('{"format": "amodal-manifest", ')
    with pytest.raises(manifests.InputError, match="manifest.json: not valid JSON"):
        validate(dataset)
    shutil.rmtree(dataset)
    with pytest.raises(manifests.InputError, match="no such manifest"):
        validate(dataset / "manifest.json")
