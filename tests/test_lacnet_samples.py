"""Whole-image torch Dataset and its collate: a DataLoader with workers gives the manifest's own
samples, batched where they can be stacked and listed where they cannot."""
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader
from torch.utils.data._utils.collate import default_collate

import manifests
from datagen.toy_scenes import write_synthetic
from lacnet.samples import SampleDataset, collate_samples


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("samples"), images=5, val_images=1, height=40, width=48)


def test_two_workers_give_every_sample_of_the_split_in_order(manifest):
    loader = DataLoader(SampleDataset(manifest, "train"), batch_size=2, num_workers=2, collate_fn=collate_samples)
    batches = list(loader)
    assert [len(b["key"]) for b in batches] == [2, 2, 1]
    truth = manifests.load(manifest, "train")
    keys = [key for b in batches for key in b["key"]]
    assert keys == [truth[i].key for i in range(len(truth))]
    first = batches[0]
    assert first["rgb"].shape == (2, 3, 40, 48) and first["rgb"].dtype == torch.uint8
    assert first["depth"].shape == (2, 1, 40, 48) and first["depth"].dtype == torch.float32
    for b, batch in enumerate(batches):
        for j in range(len(batch["key"])):
            s = truth[2 * b + j]
            assert np.array_equal(batch["rgb"][j].permute(1, 2, 0).numpy(), s.rgb)
            assert np.array_equal(batch["depth"][j, 0].numpy(), s.depth)
            assert np.array_equal(batch["visible_masks"][j].numpy(), s.visible_masks)
            assert np.array_equal(batch["amodal_masks"][j].numpy(), s.amodal_masks)
            assert batch["instance_ids"][j].tolist() == list(s.instance_ids)
            assert np.allclose(batch["K"][j].numpy(), s.K)


def test_instance_counts_differ_so_the_default_collate_cannot_batch_them(manifest):
    data = SampleDataset(manifest, "train")
    counts = {len(data[i]["visible_masks"]) for i in range(len(data))}
    assert len(counts) > 1
    with pytest.raises(RuntimeError):
        default_collate([{"m": data[i]["visible_masks"]} for i in range(len(data))])


def test_images_of_different_sizes_stay_a_list(tmp_path, manifest):
    other = write_synthetic(tmp_path / "small", images=1, height=32, width=32, seed=3)
    batch = collate_samples([SampleDataset(manifest, "train")[0], SampleDataset(other, "train")[0]])
    assert isinstance(batch["rgb"], list) and [t.shape for t in batch["rgb"]] == [(3, 40, 48), (3, 32, 32)]
