"""One rule decides every claim of the results page: the one-sided paired t-test over a group's
seeds of LAC-Net's per-seed leads, Holm-adjusted over the group's claims; a confirmation group
decides nothing below 5 seeds, the seeds that chose the recipe decide nothing at all, and the grasp
claims are decided by the t-test over seeds, the per-object sign test only supporting them."""
import pytest
from results_fixtures import demo_folder

from amodal.evaluation.compare import holm, paired_t_test
from benchmarks import results
from benchmarks.demo_seeds import CHOSE, NOT_DECIDED, NOT_SUPPORTED, SUPPORTED, GroupSplit


def test_holm_adjusts_as_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04; the last kept at 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.6]) == [1.0, 1.0], "capped at 1, never below a smaller p's"
    assert holm([0.02]) == [0.02] and holm([]) == []
    assert holm([0.01, 0.01, 0.2]) == pytest.approx([0.03, 0.03, 0.2])


def claims(record: dict, kind: str) -> dict:
    group = next(g for g in record["groups"] if g["kind"] == kind)
    return {c["id"]: c for c in group["claims"]}


def test_five_confirmation_seeds_with_steady_leads_are_supported_with_holms_correction(tmp_path):
    full, occ = [1.0, 2.0, 3.0, 2.0, 2.0], [2.0, 4.0, 3.0, 3.0, 3.0]
    folders = [demo_folder(tmp_path, 800 + s, lead_full=f, lead_occ=o) for s, f, o in zip(range(5), full, occ)]
    record = results.collect(folders, GroupSplit(choice_seeds=()))
    found = claims(record, "confirmation")
    # both grasp leads are the same on every seed: no spread, so each takes the sign test's 0.5^5, the two
    # largest p-values of the four; Holm multiplies occ's p by 4, full's by 3 and the grasps' by 2 and 1
    p_full, p_occ = paired_t_test(full)[1], paired_t_test(occ)[1]
    assert found["heldout/miou_full"]["p_holm"] == pytest.approx(3 * p_full)
    assert found["heldout/miou_occ"]["p_holm"] == pytest.approx(4 * p_occ)
    grasps = [c for name, c in found.items() if name.startswith("grasp/")]
    assert len(grasps) == 2 and all(c["p"] == 0.5 ** 5 and c["p_holm"] == 2 * 0.5 ** 5 for c in grasps)
    assert [c["decision"] for c in grasps] == [NOT_SUPPORTED] * 2, "five ties of +k are the sign test's 1/32"
    assert found["heldout/miou_full"]["decision"] == found["heldout/miou_occ"]["decision"] == SUPPORTED
    page = results.page(record)
    assert f"**supported (Holm-adjusted p = {results.pv(3 * p_full)} over 5 seeds)**" in page
    assert "(mean +2.0); the same lead on every seed, no t-test: the sign test over 5 seeds, p = 0.031: " \
           "**not supported (Holm-adjusted p = 0.062 over 5 seeds)**" in page
    assert "Holm's family of these seeds (4 claims): held-out mIoU full vs the better baseline; " in page
    assert "p = 0.002: **supported (Holm-adjusted p = 0.005 over 5 seeds)**. Supporting figure, deciding nothing: " \
           "pooled lead 95 % interval +1.7 to +2.3 resampling 15 scenes (30 instances)" in page
    assert "t = 9.49, p = 0.0003: **supported (Holm-adjusted p = 0.001 over 5 seeds)**" in page


def test_three_confirmation_seeds_decide_nothing(tmp_path):
    folders = [demo_folder(tmp_path, s, lead_full=lead) for s, lead in zip((811, 823, 839), (5.0, 6.0, 7.0))]
    record = results.collect(folders, GroupSplit(choice_seeds=(0,)))
    assert [g["kind"] for g in record["groups"]] == ["confirmation"]
    assert {c["decision"] for c in claims(record, "confirmation").values()} == {NOT_DECIDED}
    page, block = results.page(record), results.readme_block(record)
    assert page.count("**not decided: 3 seeds, the rule needs 5**") == 4
    assert "No claim is decided over these seeds" in page
    assert "one-sided paired t-test over 3 seeds" in page, "the p-values stay as figures"
    assert "| held-out mIoU full vs the better baseline | 76.0 vs visible 70.0, +6.0: **not decided" in block


def test_the_seeds_that_chose_the_recipe_never_confirm_it(tmp_path):
    folders = [demo_folder(tmp_path, s, lead_full=2.0 + s / 10) for s in range(5)]
    record = results.collect(folders, GroupSplit(choice_seeds=(0, 1, 2, 3, 4)))
    found = claims(record, "choice")
    assert {c["decision"] for c in found.values()} == {CHOSE}
    assert all(c["p_holm"] is not None for c in found.values()), "its p-values are figures"
    page = results.page(record)
    assert "## Seeds that chose the recipe (0, 1, 2, 3, 4)" in page and "supported" not in page.split("## Seeds")[1]
    assert "**these seeds chose the recipe, no confirmation (p = " in page


def test_grasp_claims_are_decided_by_the_t_test_over_seeds_not_by_the_sign_test(tmp_path):
    # seeds 0, 2, 4: LAC-Net Good on 6 objects, the hull on none; seeds 1, 3: LAC-Net on 1, the hull on 2:
    # the pooled objects split 18 to 2 (sign test p = 4e-4), the per-seed differences +6, -1, ... do not
    # (t-test p = 0.07); the visible centre loses two objects on seeds 0, 2, 4 and one on seeds 1, 3: 8 to 0
    # objects, +2, +1, +2, +1, +2 a seed (t-test p = 0.001)
    wide, narrow = {"lacnet": 6, "convex-hull": 0, "visible": 4, "gt-amodal": 8}, \
                   {"lacnet": 1, "convex-hull": 2, "visible": 0, "gt-amodal": 8}
    folders = [demo_folder(tmp_path, 900 + s, good=wide if s % 2 == 0 else narrow) for s in range(5)]
    found = claims(results.collect(folders, GroupSplit(choice_seeds=())), "confirmation")
    hull, visible = found["grasp/convex-hull"], found["grasp/visible"]
    assert hull["leads"] == [6, -1, 6, -1, 6] and hull["p"] == pytest.approx(paired_t_test(hull["leads"])[1])
    assert (hull["support"]["wins"], hull["support"]["losses"]) == (18, 2) and hull["support"]["p"] < 0.001
    assert hull["decision"] == NOT_SUPPORTED and hull["p_holm"] > 0.05
    assert visible["leads"] == [2, 1, 2, 1, 2] and (visible["support"]["wins"], visible["support"]["losses"]) == (8, 0)
    assert visible["decision"] == SUPPORTED
    assert visible["p_holm"] == pytest.approx(4 * paired_t_test([2, 1, 2, 1, 2])[1])
