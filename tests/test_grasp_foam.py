"""Foam in the grasp physics (``foam_physics="local"``): a carton under a measured depth of foam
is grasped with the foam off and on. Expanded polystyrene pushes back on the hand but too little
to change the outcome; a heap of dense grains stops the hand and pins the carton."""
import numpy as np
import pytest
from foam_fixtures import buried_box_sample
from grasp_fixtures import library

from amodal.grasp.foam_contact import FoamContactConfig, Surface, window_spheres
from amodal.grasp.runner import ReplayConfig, replay_trial

CARTON_TOP, CAMERA_HEIGHT = 0.05, 0.6
DENSE = FoamContactConfig(density=2500.0)  # glass beads: bulk 1500 kg/m^3, like dry sand


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    root = tmp_path_factory.mktemp("foam-meshes")
    return root, library(root)


def foam_over_top(sample) -> float:
    """Foam depth (m) over the carton's top, measured in the depth image at the mask's centre."""
    v, u = (int(round(c.mean())) for c in np.nonzero(sample.amodal_masks[0]))
    return CAMERA_HEIGHT - float(np.median(sample.depth[v - 2:v + 3, u - 2:u + 3])) - CARTON_TOP


def test_fingers_push_through_3cm_of_foam(lib):
    root, meshes = lib
    sample = buried_box_sample(root, depth=0.03)
    assert sample.visible_masks[0].sum() == 0 and foam_over_top(sample) == pytest.approx(0.03, abs=0.006)
    mask = sample.amodal_masks[0]
    off = replay_trial(sample, 0, mask, ReplayConfig(foam_physics="off"), meshes)
    light = replay_trial(sample, 0, mask, ReplayConfig(), meshes)
    dense = replay_trial(sample, 0, mask, ReplayConfig(foam=DENSE), meshes)
    assert "foam" not in off and off["outcome"] == "Good"
    assert light["outcome"] == "Good" and light["foam"]["bodies"] > 50 and light["foam"]["sunk"] > 10
    assert 0.05 < light["foam"]["peak_hand_push"] < 1.0, "polystyrene pushes back, but weakly"
    assert dense["foam"]["peak_hand_push"] > 3.0 and dense["outcome"] == "Fail", \
        "the guarded descent stops in dense grains"
    assert dense["rise"] < 0.01


def test_an_object_pinned_under_a_deep_heap_is_not_lifted(lib):
    root, meshes = lib
    sample = buried_box_sample(root, depth=0.08)
    assert foam_over_top(sample) > 0.04, "the fingers reach 9 cm and more into the foam beside the carton"
    mask = sample.amodal_masks[0]
    assert replay_trial(sample, 0, mask, ReplayConfig(foam_physics="off"), meshes)["outcome"] == "Good"
    pinned = replay_trial(sample, 0, mask, ReplayConfig(foam=DENSE), meshes)
    assert pinned["outcome"] == "Fail" and pinned["rise"] < 0.01
    assert pinned["foam"]["peak_target_load"] > 5.0, "the heap weighs on the carton"
    light = replay_trial(sample, 0, mask, ReplayConfig(), meshes)
    assert light["outcome"] == "Good", "polystyrene foam (18 g per litre) does not hold a 0.2 kg carton down"
    assert 0.0 < light["foam"]["peak_target_load"] < 0.5


def test_window_and_surface_of_the_foam():
    spheres = np.array([[0.0, 0.0, 0.01, 0.003], [0.05, 0.0, 0.02, 0.003], [0.3, 0.0, 0.03, 0.003]])
    chosen = window_spheres(spheres, np.array([0.0, 0.0]), np.array([[0.2, -0.01], [0.25, 0.01]]), 0.06)
    assert chosen.tolist() == [0, 1, 2], "near the grasp point or 5 cm from the footprint"
    assert window_spheres(spheres, np.array([0.0, 0.0]), np.array([[0.0, 0.0], [0.0, 0.0]]), 0.06).tolist() == [0, 1]
    surface = Surface(spheres)
    np.testing.assert_allclose(surface.at(np.array([[0.0, 0.0], [0.05, 0.002], [0.1, 0.0]])), [0.013, 0.023, -np.inf])


def test_replay_rejects_an_unknown_foam_physics(lib, tmp_path):
    from grasp_fixtures import box_sample, write_manifest

    from amodal.grasp.runner import replay
    from manifests.errors import ConfigError
    root, _ = lib
    manifest = write_manifest(tmp_path / "m", [box_sample(root)], root / "objects")
    with pytest.raises(ConfigError, match="foam_physics"):
        replay(manifest, lambda sample, visible: visible, ReplayConfig(foam_physics="full"))


def test_a_trial_on_foam_taken_from_a_store_is_the_trial_on_regenerated_foam(lib, tmp_path):
    from datagen.foam_store import FoamStore
    root, meshes = lib
    sample = buried_box_sample(root, depth=0.03)
    mask = sample.amodal_masks[0]
    store = FoamStore(tmp_path / "foam")
    plain = replay_trial(sample, 0, mask, ReplayConfig(), meshes)
    kept, taken = (replay_trial(sample, 0, mask, ReplayConfig(), meshes, foam_store=store) for _ in range(2))
    assert store.path(sample.meta["scene"]).is_file(), "the first trial keeps the regenerated foam"
    same = [{k: v for k, v in record.items() if k != "seconds"} for record in (plain, kept, taken)]
    assert same[0]["foam"]["bodies"] > 50 and same[0] == same[1] == same[2]
