"""amodal occlude: objects of a real frame pasted over others give known amodal masks."""
import numpy as np
import pytest
from convert_fixtures import digest, run_cli
from real_fixtures import toy_frames, write_panel

import manifests
from converters.occlusion_paste import HIDDEN_RING, PASTED, choose_shift, hidden_in_frame


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """The toy panel converted: a dataset of real-frame layout (amodal unknown)."""
    root = tmp_path_factory.mktemp("occlude")
    write_panel(root / "panel", toy_frames(2))
    assert run_cli("convert", "rgbd-folder", root / "panel", "--out", root / "frames") == 0
    return root / "frames"


def occlude(frames, out, *options):
    assert run_cli("occlude", frames, "--out", out, *options) == 0
    return manifests.load(out)


def test_target_keeps_its_mask_as_amodal_and_loses_the_pasted_pixels(frames, tmp_path):
    ds = occlude(frames, tmp_path / "occ", "--cover", "0.2:0.5", "--per-object", "2")
    source = manifests.load(frames)
    assert len(ds) > 0
    for i in range(len(ds)):
        s = ds[i]
        paste = s.meta["occlusion_paste"]
        original = source.get(paste["source_key"])
        rows = {int(v): k for k, v in enumerate(s.instance_ids)}
        t, o, p = rows[paste["target"]], rows[paste["occluder"]], rows[paste["pasted"]]
        assert s.key == f"{original.key}_t{paste['target']}_v{paste['version']}" and s.meta["amodal"] == PASTED
        pasted = s.visible_masks[p]
        n = len(original)
        assert np.array_equal(s.amodal_masks[:n], original.visible_masks)             # amodal = visible before
        assert np.array_equal(s.visible_masks[:n], original.visible_masks & ~pasted)  # visible = that minus the paste
        assert np.array_equal(s.amodal_masks[p], pasted) and s.categories[p] == original.categories[o]
        dx, dy = paste["shift"]
        assert np.array_equal(pasted, np.roll(original.visible_masks[o], (dy, dx), axis=(0, 1)))
        ys, xs = np.nonzero(original.visible_masks[o])
        assert np.array_equal(s.rgb[ys + dy, xs + dx], original.rgb[ys, xs])
        covered = original.visible_masks[t] & pasted
        assert covered.sum() / original.visible_areas[t] == pytest.approx(paste["covered"])
        assert 0.2 <= paste["covered"] <= 0.5 and s.occluded_rate[t] == pytest.approx(paste["covered"])
        both = pasted & (original.depth > 0) & (s.depth > 0)
        assert (s.depth[both] <= original.depth[both] - paste["gap"] + 1e-6).all()   # in front where it covers
        assert paste["depth_shift"] <= 0
        hidden = hidden_in_frame(original.depth, original.visible_masks, paste["gap"])
        assert paste["hidden_in_frame"] == [int(i) for i in original.instance_ids[hidden]]
    assert run_cli("manifest", "validate", tmp_path / "occ") == 0


def test_an_object_behind_a_nearer_one_is_hidden_in_the_frame():
    depth = np.full((40, 60), 1.0, np.float32)        # the table
    back, front, alone = (np.zeros((40, 60), bool) for _ in range(3))
    back[10:30, 5:25] = True                           # 0.90 m, its right side against the front one
    front[10:30, 25:35] = True                         # 0.85 m: 5 cm nearer
    alone[10:30, 45:55] = True                         # 0.90 m, table all round
    depth[back], depth[front], depth[alone] = 0.90, 0.85, 0.90
    visible = np.stack([back, front, alone])
    assert hidden_in_frame(depth, visible, 0.02).tolist() == [True, False, False]
    assert hidden_in_frame(depth, visible, 0.06).tolist() == [False, False, False]   # a step under the gap
    holes = depth.copy()
    holes[:, 25:25 + HIDDEN_RING] = 0                  # the sensor sees nothing where the two meet
    assert hidden_in_frame(holes, visible, 0.02).tolist() == [False, False, False]


def test_the_same_seed_gives_the_same_dataset(frames, tmp_path):
    occlude(frames, tmp_path / "a", "--seed", "3")
    occlude(frames, tmp_path / "b", "--seed", "3")
    occlude(frames, tmp_path / "c", "--seed", "4")
    a, b, c = (digest(tmp_path / name)["shards"] for name in "abc")
    assert a == b and a != c


def test_a_shift_covers_the_asked_share_and_keeps_the_copy_inside():
    target = np.zeros((40, 50), bool)
    target[10:30, 10:30] = True                       # 400 px
    occluder = np.zeros_like(target)
    occluder[0:10, 40:50] = True                      # 100 px: at most 25 % of the target
    rng = np.random.default_rng(0)
    dy, dx, covered = choose_shift(target, occluder, 0.2, (0.1, 0.3), rng)
    moved = np.roll(occluder, (dy, dx), axis=(0, 1))
    assert (moved & target).sum() / 400 == covered and abs(covered - 0.2) <= 0.02 and 0.1 <= covered <= 0.3
    assert 0 <= dy <= 30 and -40 <= dx <= 0
    assert choose_shift(target, occluder, 0.45, (0.2, 0.5), rng)[2] == 0.25  # as near as the occluder reaches
    assert choose_shift(target, occluder, 0.45, (0.4, 0.5), rng) is None     # the occluder is too small


@pytest.mark.parametrize("options, words", [
    (["--cover", "0.2:1.5"], "--cover: cover='0.2:1.5': need 0 < LO <= HI < 1 (shares of the target's visible area)"),
    (["--per-object", "0"], "--per-object: per_object=0: need >= 1"),
])
def test_bad_options_stop_with_one_line(frames, tmp_path, capsys, options, words):
    assert run_cli("occlude", frames, "--out", tmp_path / "occ", *options) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"amodal: error: {words}"]
    assert not (tmp_path / "occ").exists()


def test_a_cover_given_high_to_low_is_refused_by_the_parser(frames, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        run_cli("occlude", frames, "--out", tmp_path / "occ", "--cover", "0.6:0.2")
    errors = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert exit_.value.code == 2 and errors == [
        "amodal occlude: error: argument --cover: 0.6:0.2: LO must not exceed HI (give the low end first)"]
    assert not (tmp_path / "occ").exists()


def test_eval_refuses_frames_whose_amodal_masks_are_unknown(frames, capsys):
    assert run_cli("eval", frames, "--method", "convex-hull") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no amodal ground truth" in err[0] and "amodal occlude" in err[0]
