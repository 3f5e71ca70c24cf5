"""Paired comparisons: bootstrap interval of a mean difference over instances or scenes, exact sign
test per pair or per object, the t-test over seeds, row pairing, the scene of an image."""
import numpy as np
import pytest

from amodal.evaluation.compare import bootstrap_difference, paired, paired_t_test, scenes_of, sign_test, unit_sign_test


def test_rows_pair_by_key_and_instance_and_skip_missing_values():
    a = [{"key": "x", "instance_id": 1, "iou": 50.0}, {"key": "x", "instance_id": 2, "iou": None},
         {"key": "y", "instance_id": 1, "iou": 70.0}]
    b = [{"key": "y", "instance_id": 1, "iou": 60.0}, {"key": "x", "instance_id": 1, "iou": 40.0},
         {"key": "x", "instance_id": 2, "iou": 10.0}]
    pairs = paired(a, b, "iou")
    assert pairs.a.tolist() == [50.0, 70.0] and pairs.b.tolist() == [40.0, 60.0]
    assert pairs.keys == ["x", "y"] and pairs.instance_ids == [1, 1] and len(pairs) == 2
    assert pairs.units({"x": "s0", "y": "s0"}) == ["s0", "s0"] and pairs.units(None) == ["x", "y"]
    assert pairs.units({"x": "s0"}, per_object=True) == ["s0/1", "y/1"]


def test_bootstrap_interval_covers_the_shift_and_is_seeded():
    rng = np.random.default_rng(1)
    b = rng.uniform(0, 100, 400)
    a = b + 5 + rng.normal(0, 10, 400)
    lo, hi = bootstrap_difference(a, b)
    assert lo < 5 < hi and hi - lo < 4
    assert bootstrap_difference(a, b) == (lo, hi)
    lo0, hi0 = bootstrap_difference(b + rng.normal(0, 10, 400), b)
    assert lo0 < 0 < hi0
    with pytest.raises(ValueError):
        bootstrap_difference(np.zeros(0), np.zeros(0))


def test_sign_test_counts_discordant_pairs_only():
    a = np.array([True] * 10 + [False] * 5 + [True] * 2)
    b = np.array([False] * 10 + [False] * 5 + [True] * 2)
    wins, losses, p = sign_test(a, b)
    assert (wins, losses) == (10, 0) and p == pytest.approx(2 / 2 ** 10)
    assert sign_test(b, a)[2] == pytest.approx(p)
    assert sign_test(a, a) == (0, 0, 1.0)
    assert sign_test(np.array([True, False]), np.array([False, True]))[2] == 1.0


def test_two_identical_views_per_scene_widen_the_scene_interval_by_sqrt_2():
    rng = np.random.default_rng(3)
    b = rng.uniform(0, 100, 300)
    a = b + rng.normal(2, 10, 300)
    twice_a, twice_b = np.repeat(a, 2), np.repeat(b, 2)        # every instance seen in two views
    scenes = [f"scene{i}" for i in np.repeat(np.arange(300), 2)]
    lo, hi = bootstrap_difference(twice_a, twice_b)
    slo, shi = bootstrap_difference(twice_a, twice_b, units=scenes)
    assert (shi - slo) / (hi - lo) == pytest.approx(np.sqrt(2), rel=0.1)
    assert (shi - slo) == pytest.approx(np.subtract(*bootstrap_difference(a, b)[::-1]), rel=0.1), \
        "a scene of two copies carries what one copy does"


def test_the_sign_test_counts_one_pair_per_object_in_a_scene():
    # three objects each in two views: one object Good in both views for a only, one split, one tie
    a = np.array([True, True, True, False, False, False])
    b = np.array([False, False, False, True, False, False])
    units = ["s/1", "s/1", "s/2", "s/2", "s/3", "s/3"]
    wins, losses, p, n = unit_sign_test(a, b, units)
    assert (wins, losses, n) == (1, 0, 3) and p == 1.0
    assert sign_test(a, b)[:2] == (3, 1)


def test_the_t_test_over_seeds_gives_the_textbook_p_value():
    t, p = paired_t_test([1.0, 2.0, 3.0])      # mean 2, sd 1, n 3: t = 2 sqrt(3), 2 degrees of freedom
    assert t == pytest.approx(2 * np.sqrt(3))
    # Student's t on 2 degrees of freedom has the closed form P(T > t) = (1 - t / sqrt(t^2 + 2)) / 2
    assert p == pytest.approx((1 - t / np.sqrt(t * t + 2)) / 2, rel=1e-9) and p == pytest.approx(0.0371, abs=1e-4)
    assert paired_t_test([2.9, 2.9, 2.9]) == (np.inf, 0.125), "no spread: the sign test's 0.5^n, not 0"
    assert paired_t_test([0.0, 0.0]) == (-np.inf, 1.0)
    assert paired_t_test([-1.0, 0.0, 1.0]) == (0.0, 0.5)
    with pytest.raises(ValueError):
        paired_t_test([1.0])


def test_the_scene_of_an_image_is_read_from_the_dataset(tmp_path):
    from eval_fixtures import hand_sample, random_sample, write_manifest
    one, two = hand_sample(), random_sample(0)
    one.meta, two.meta = {"scene_index": 4, "view": 0}, {}
    manifest = write_manifest(tmp_path, {"test": [one, two]})
    assert scenes_of(manifest) == {one.key: "scene_index=4", two.key: two.key}
