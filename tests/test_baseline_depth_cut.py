"""The depth-cut convex hull: hull pixels where the depth shows something behind the object are
dropped; those hidden by something in front of it, or of no valid depth, are kept."""
import numpy as np
from eval_fixtures import make_sample, rect, stack

from amodal.evaluation.baselines import (
    BASELINES,
    CONVEX_HULL_DEPTH,
    DEPTH_TOLERANCE_M,
    HULL_TOLERANCES_M,
    baseline_help,
    convex_hull,
    depth_cut,
)
from amodal.evaluation.predictor import made_by


def l_shaped_scene(*, hole: bool = False):
    """30x30: an L-shaped visible mask at 0.50 m (rows 5..24 of cols 5..9 and cols 5..24 of rows
    20..24) whose hull's triangle holds the background at 1.00 m, except a block at rows 10..14,
    cols 14..18 that is an occluder at 0.40 m; ``hole``: the background's depth invalid (0)."""
    visible = rect((30, 30), (5, 24), (5, 9)) | rect((30, 30), (20, 24), (5, 24))
    occluder = rect((30, 30), (10, 14), (14, 18))
    sample = make_sample(stack(visible & ~occluder, occluder, shape=(30, 30)),
                         stack(visible | occluder, occluder, shape=(30, 30)), key="l")
    sample.depth[:] = 0.0 if hole else 1.0
    sample.depth[visible] = 0.5
    sample.depth[occluder] = 0.4
    return sample, visible, occluder


def test_hull_pixels_over_the_far_background_are_dropped_and_those_behind_an_occluder_kept():
    sample, visible, occluder = l_shaped_scene()
    hull = convex_hull(sample, visible[None])[0]
    cut = BASELINES[CONVEX_HULL_DEPTH](sample, visible[None])[0]
    assert (hull & ~visible & ~occluder).sum() > 50  # the hull does reach over the background
    np.testing.assert_array_equal(cut, visible | (hull & occluder))


def test_pixels_of_invalid_depth_and_those_within_the_tolerance_are_kept():
    sample, visible, _ = l_shaped_scene(hole=True)
    hull = convex_hull(sample, visible[None])
    np.testing.assert_array_equal(depth_cut(sample, visible[None], hull), hull)
    sample, visible, occluder = l_shaped_scene()
    sample.depth[~visible & ~occluder] = 0.5 + DEPTH_TOLERANCE_M / 2  # a slope of the object itself
    np.testing.assert_array_equal(depth_cut(sample, visible[None], hull), hull)


def test_the_nearest_visible_pixel_sets_the_depth_a_hidden_part_may_have():
    """A visible mask whose left half is at 0.5 m and right half at 0.8 m: background at 0.7 m is
    behind the left half's pixels, in front of the right half's."""
    visible = rect((20, 40), (2, 17), (2, 37)) & ~rect((20, 40), (6, 13), (6, 33))  # a frame
    sample = make_sample(visible[None], visible[None], key="frame")
    sample.depth[:] = 0.7
    sample.depth[visible & (np.arange(40) < 20)] = 0.5
    sample.depth[visible & (np.arange(40) >= 20)] = 0.8
    hull = convex_hull(sample, visible[None])
    cut = depth_cut(sample, visible[None], hull)[0]
    inside = hull[0] & ~visible
    assert not cut[inside & (np.arange(40) < 15)].any()  # nearest the 0.5 m side: dropped
    assert cut[inside & (np.arange(40) >= 25)].all()  # nearest the 0.8 m side: kept


def test_each_depth_cut_hull_cuts_at_its_own_tolerance_and_its_reports_say_which():
    sample, visible, occluder = l_shaped_scene()
    hull = convex_hull(sample, visible[None])
    background = ~visible & ~occluder
    assert len(set(HULL_TOLERANCES_M.values())) == len(HULL_TOLERANCES_M) > 1
    for name, tolerance in HULL_TOLERANCES_M.items():
        baseline = BASELINES[name]
        assert f"{tolerance * 100:g} cm behind the object" in baseline_help(name)
        sample.depth[background] = 0.5 + 0.9 * tolerance  # within this hull's tolerance: kept
        np.testing.assert_array_equal(baseline(sample, visible[None]), hull)
        sample.depth[background] = 0.5 + 1.1 * tolerance  # past it: dropped
        np.testing.assert_array_equal(baseline(sample, visible[None])[0], visible | (hull[0] & occluder))
        assert made_by({"settings": {"depth_cut_m": tolerance}}, baseline)
        assert not made_by({"settings": {}}, baseline), "a report made before the tolerance was recorded is stale"
