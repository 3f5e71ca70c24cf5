"""Replayed grasps on a rebuilt scene: a carton grasped in its middle is Good, at one end Poor,
the outcome repeats exactly, and what cannot be grasped is a Fail with its reason."""
import numpy as np
import pytest
from grasp_fixtures import box_sample, library

from amodal.grasp.kinova import ArmConfig
from amodal.grasp.regions import split_regions
from amodal.grasp.runner import ReplayConfig, replay_trial

OUTCOME = ("outcome", "reason", "region", "aimed_region", "pixel", "rise")


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    root = tmp_path_factory.mktemp("meshes")
    return box_sample(root), ReplayConfig(), library(root)


def end_of(mask: np.ndarray) -> np.ndarray:
    """The half of ``mask`` beyond its centre along its principal axis (a visible end)."""
    regions = split_regions(mask)
    v, u = np.nonzero(mask)
    t = regions.projection(np.stack([u, v], axis=1))
    out = np.zeros_like(mask)
    keep = t > np.median(t)
    out[v[keep], u[keep]] = True
    return out


def test_unoccluded_box_grasped_at_its_centre_is_good(box):
    sample, config, lib = box
    assert sample.occluded_rate[0] == 0
    record = replay_trial(sample, 0, sample.amodal_masks[0], config, lib)
    assert record["outcome"] == "Good" and record["region"] == "A" and record["reason"] == ""
    assert record["rise"] == pytest.approx(config.grasp.lift, abs=0.01)


def test_grasp_at_the_centre_of_one_end_is_poor(box):
    sample, config, lib = box
    record = replay_trial(sample, 0, end_of(sample.amodal_masks[0]), config, lib)
    assert record["aimed_region"] == "B"
    assert record["outcome"] == "Poor" and record["region"] == "B"


def test_a_trial_gives_the_same_outcome_when_rerun(box):
    sample, config, lib = box
    mask = end_of(sample.amodal_masks[0])
    first, second = (replay_trial(sample, 0, mask, config, lib) for _ in range(2))
    assert {k: first[k] for k in OUTCOME} == {k: second[k] for k in OUTCOME}


def test_out_of_reach_is_a_fail_with_its_reason(box):
    sample, config, lib = box
    far = ReplayConfig(arm=ArmConfig(mount=(-1.6, 0.0, 0.0)))
    record = replay_trial(sample, 0, sample.amodal_masks[0], far, lib)
    assert record["outcome"] == "Fail" and record["reason"].startswith("unreachable: IK misses the pose")


def test_empty_mask_is_a_fail_without_simulation(box):
    sample, config, lib = box
    record = replay_trial(sample, 0, np.zeros_like(sample.amodal_masks[0]), config, lib)
    assert record["outcome"] == "Fail" and record["reason"] == "no grasp point: mask: empty"
