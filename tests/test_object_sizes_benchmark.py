"""benchmarks.object_sizes: an instance's size is the extent of its back-projected visible pixels,
read from a real manifest; instances mostly hidden are left out."""
import numpy as np
import pytest
from eval_fixtures import rect, write_manifest

import manifests
from benchmarks.object_sizes import dataset_sizes, extent

K = np.array([[100.0, 0.0, 40.0], [0.0, 100.0, 30.0], [0.0, 0.0, 1.0]])


def _scene() -> manifests.Sample:
    """A 60 x 61 px plate at 0.5 m (30 cm wide at f = 100 px) and a strip half covered by it."""
    shape = (60, 80)
    plate, strip = rect(shape, (10, 40), (10, 69)), rect(shape, (30, 55), (30, 40))
    depth = np.full(shape, 2.0, np.float32)
    depth[strip], depth[plate] = 0.8, 0.5
    return manifests.Sample(rgb=np.zeros(shape + (3,), np.uint8), depth=depth,
                            visible_masks=np.stack([plate, strip & ~plate]), amodal_masks=np.stack([plate, strip]),
                            K=K, key="plate")


def test_a_plate_s_extent_is_its_width_in_metres():
    sample = _scene()
    size = extent(sample.depth, sample.visible_masks[0], K)
    assert size == pytest.approx(0.96 * 60 * 0.5 / 100, abs=0.01), "2nd to 98th percentile of a 30 cm side"
    doubled = extent(sample.depth * 2, sample.visible_masks[0], K)
    assert doubled == pytest.approx(2 * size, rel=1e-6), "twice as far, the same pixels: twice as large"
    assert extent(sample.depth, rect((60, 80), (0, 3), (0, 3)), K) is None, "too few points"


def test_mostly_hidden_instances_are_left_out(tmp_path):
    path = write_manifest(tmp_path / "ds", {"test": [_scene()]})
    extents, shares = dataset_sizes(str(path), images=10, max_covered=0.2)
    assert len(extents) == 1 and extents[0] == pytest.approx(0.29, abs=0.01)
    assert shares[0] == pytest.approx(np.sqrt(31 * 60 / (60 * 80)))
    assert len(dataset_sizes(str(path), images=10, max_covered=1.0)[0]) == 2
