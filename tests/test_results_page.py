"""benchmarks.results collects the demo folders' figures into one record and renders docs/RESULTS.md
and the README's claims table from it alone; runs of different code are not pooled unless asked,
and then the page says so; the novel-shape set holds no training class and the page counts it."""
import json
import shlex
import shutil
from pathlib import Path

import pytest
from results_fixtures import CODE, NOVEL_OBJECTS, demo_folder

from benchmarks import results, unseen_classes
from benchmarks.demo_seeds import GroupSplit
from datagen import assets, shapes
from manifests.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def readme(path: Path) -> Path:
    path.write_text(f"# A readme\n\n{results.RESULTS_BEGIN}\nold table\n{results.RESULTS_END}\n\nbelow\n")
    return path


def test_the_committed_page_and_readme_block_are_the_committed_record_rendered():
    record = results.read_record(ROOT / "docs/results.json")
    assert results.page(record) == (ROOT / "docs/RESULTS.md").read_text()
    text = (ROOT / "README.md").read_text()
    assert results.REAL_BEGIN in text.split("\n"), "the README shows the real-frames table from the record"
    assert results.readme_text(record, text, ROOT / "README.md") == text


def test_the_page_is_rendered_from_the_record_alone_and_the_same_each_time(tmp_path):
    folders = [demo_folder(tmp_path, s, lead_full=lead) for s, lead in zip((0, 1, 811), (1.0, 2.0, 3.0))]
    page, block, record = tmp_path / "RESULTS.md", readme(tmp_path / "README.md"), tmp_path / "results.json"
    outputs = ["--json", str(record), "--out", str(page), "--readme", str(block)]
    assert results.main(["--choice-seeds", "0,1", *map(str, folders), *outputs]) == 0
    first, first_readme = page.read_text(), block.read_text()
    assert first.startswith("# Results\n\nWritten by `python -m benchmarks.results --choice-seeds 0,1 demo-0 demo-1 "
                            "demo-811` from the report JSONs")
    assert "## Seeds that chose the recipe (0, 1)" in first and "## Confirmation seeds (811)" in first
    assert "| 1 | 1.0 | 2.5 | 3.5 |" in first, "minutes per stage"
    assert "| 811 | 50.0 / 60.0 | 73.0 / 23.0 | 40.0 / 10.0 | 8 | 2 / 1 / 6 |" in first, "the raw-frame chain"
    assert first_readme.startswith(f"# A readme\n\n{results.RESULTS_BEGIN}\nLAC-Net against the better simple method")
    assert first_readme.endswith(f"|\n\n{results.RESULTS_END}\n\nbelow\n") and "old table" not in first_readme
    assert "| claim | seeds that chose the recipe (0, 1) | confirmation seeds (811) |" in first_readme
    for folder in folders:
        shutil.rmtree(folder)
    assert results.main(["--render-only", *outputs]) == 0
    assert page.read_text() == first and block.read_text() == first_readme
    loaded = results.read_record(record)
    assert results.page(loaded) == results.page(loaded) == first
    assert loaded["choice_seeds"] == [0, 1] and loaded["rule"]["min_seeds"] == 5
    assert [r["code"] for g in loaded["groups"] for r in g["runs"]] == [None] * 3


def test_each_seed_has_its_real_frames_figures_beside_the_synthetic_ones(tmp_path):
    folders = [demo_folder(tmp_path, s, real_hits=hits) for s, hits in ((0, 5), (811, 8))]
    folders.append(demo_folder(tmp_path, 823))                     # run without --real
    page = results.page(results.collect(folders, GroupSplit(choice_seeds=(0,))))
    choice, confirmation = page.split("## Confirmation seeds")
    assert "The panel: 4 real RGB-D frames, 20 labelled objects; its occluded versions (`amodal occlude`): 30 " \
           "images, 200 instances of which 60 covered. How the labels were made: by hand." in choice
    assert "| 0 | 5 / 20 (25.0 %) | 5 / 25 (20.0 %) | 10.0 | 90.0 / 0.0 | 80.0 / 35.0 | 85.0 / 30.0 |" in choice
    assert "| 811 | 8 / 20 (40.0 %) | 8 / 25 (32.0 %) |" in confirmation and "| 823 | " not in \
        confirmation.split("### On real frames")[1].split("###")[0]
    assert "These figures decide no claim" in confirmation
    assert "real" not in " ".join(c["id"] for g in results.collect(folders, GroupSplit(choice_seeds=(0,)))["groups"]
                                  for c in g["claims"])


def test_runs_of_different_code_are_not_pooled_unless_asked(tmp_path):
    other = {**CODE, "source_digest": "sha256:" + "b" * 64, "dirty": True}
    folders = [demo_folder(tmp_path, 811, code=CODE), demo_folder(tmp_path, 823, code=other)]
    with pytest.raises(InputError, match="the confirmation seeds' runs are of different code .*--allow-mixed-code"):
        results.collect(folders, GroupSplit(choice_seeds=()))
    record = results.collect(folders, GroupSplit(choice_seeds=(), allow_mixed_code=True))
    page = results.page(record)
    assert "Code: **runs of different code pooled** (`--allow-mixed-code`): aaaaaaaaaaaa, bbbbbbbbbbbb" in page
    assert "| 823 | 64a311232fae | source bbbbbbbbbbbb, 000000000000 + changes |" in page
    assert "| claim | confirmation seeds (811, 823) (runs of different code pooled) |" in results.readme_block(record)
    same = results.page(results.collect(folders[:1], GroupSplit(choice_seeds=())))
    assert "Code: every run of source digest aaaaaaaaaaaa" in same and "different code" not in same
    unrecorded = demo_folder(tmp_path, 839)
    with pytest.raises(InputError, match="demo-839: code not recorded"):
        results.collect([folders[0], unrecorded], GroupSplit(choice_seeds=()))


def test_every_run_is_of_one_recipe_and_one_folder_per_seed(tmp_path):
    folders = [demo_folder(tmp_path, 0), demo_folder(tmp_path, 811, plan_views=3)]
    with pytest.raises(InputError, match="is of recipe .*; name the recipe the page is of with --recipe"):
        results.collect(folders, GroupSplit(choice_seeds=(0,)))
    recipe = results.collect(folders[1:], GroupSplit(choice_seeds=()))["recipe"]
    with pytest.raises(InputError, match=r"demo-0 \(seed 0\) is of recipe [0-9a-f]{12}, not " + recipe):
        results.collect(folders, GroupSplit(choice_seeds=(0,), recipe=recipe))
    twice = tmp_path / "again"
    shutil.copytree(folders[0], twice)
    with pytest.raises(InputError, match="seed.* 0: more than one demo folder"):
        results.collect([folders[0], twice], GroupSplit(choice_seeds=(0,)))


def test_a_note_on_a_run_is_recorded_and_printed_under_its_group(tmp_path):
    folders = [demo_folder(tmp_path, s) for s in (0, 811)]
    notes = [(811, "cut off after 19 minutes; run again whole from the same commit"), (811, "a pause")]
    record = results.collect(folders, GroupSplit(choice_seeds=(0,)), notes=notes)
    assert record["notes"] == {"811": [text for _, text in notes]}
    assert "--note '811:a pause'" in record["command"]
    quoted = results.collect(folders, GroupSplit(choice_seeds=(0,)), notes=[(811, "LAC-Net's training")])["command"]
    assert shlex.split(quoted)[5:7] == ["--note", "811:LAC-Net's training"], "the command runs as printed"
    choice, confirmation = results.page(record).split("## Confirmation seeds")
    assert "Notes on the runs" not in choice
    assert "### Notes on the runs\n\n- seed 811: cut off after 19 minutes; run again whole from the same commit\n" \
           "- seed 811: a pause\n" in confirmation
    with pytest.raises(InputError, match="seed\\(s\\) 5: no such run"):
        results.collect(folders, GroupSplit(choice_seeds=(0,)), notes=[(5, "x")])
    assert "notes" not in results.collect(folders, GroupSplit(choice_seeds=(0,)))
    with pytest.raises(SystemExit):
        results.main(["--choice-seeds", "0", "--note", "811", *map(str, folders)])


def test_the_command_line_needs_the_choice_seeds_and_renders_only_without_folders(tmp_path, capsys):
    folder = demo_folder(tmp_path, 0)
    with pytest.raises(SystemExit) as exit_:
        results.main([str(folder)])
    assert exit_.value.code == 2 and "--choice-seeds" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        results.main(["--render-only", str(folder)])
    assert results.main(["--render-only", "--json", str(tmp_path / "none.json")]) == 2
    assert "none.json: missing" in capsys.readouterr().err
    assert results.main(["--print", "--choice-seeds", "", str(folder)]) == 0
    printed = capsys.readouterr().out
    assert "## Confirmation seeds (0)" in printed and "**one seed: no test over seeds**" in printed
    assert not (tmp_path / "docs").exists()


def test_the_novel_shapes_are_of_no_training_class():
    assert set(unseen_classes.NOVEL_CLASSES).isdisjoint(shapes.CLASSES)
    assert set(unseen_classes.NOVEL_CLASSES) <= set(assets.PYBULLET_CLASSES) and "pybullet_mug" not in \
        unseen_classes.NOVEL_CLASSES


def test_the_novel_set_is_counted_per_class_and_decided_with_the_held_out_claims(tmp_path):
    folders = [demo_folder(tmp_path, s, novel=(1.0 + s, 4.0, NOVEL_OBJECTS)) for s in range(5)]
    record = results.collect(folders, GroupSplit(choice_seeds=()))
    group = record["groups"][0]
    assert group["family"][-2:] == ["novel/miou_full", "novel/miou_occ"] and len(group["family"]) == 6
    # each seed's set: 3 scenes of 2 views, image k showing object k % 3: the duck in 2 scenes, the
    # two blobs in 2 scenes each (one scene has both)
    assert group["novel"]["census"] == {"scenes": 15, "objects": 30, "classes": {
        "duck": {"objects": 10, "scenes": 10, "meshes": 1}, "teddy": {"objects": 0, "scenes": 0, "meshes": 0},
        "blob": {"objects": 20, "scenes": 15, "meshes": 2}}}
    page = results.page(record)
    assert "| duck | 1 | 10 | 10 |\n| teddy | 0 | 0 | 0 |\n| blob | 2 | 20 | 15 |\n| the set | | 30 | 15 |" in page
    assert "duck: 1 mesh, 10 objects in 10 scenes; teddy: 0 meshes" in page
    assert "- mIoU occ on the shapes no training scene has vs the better baseline: LAC-Net 24.0 vs convex hull " \
           "20.0, lead per seed +4.0, +4.0" in page
    block = results.readme_block(record)
    assert "| mIoU full on the shapes no training scene has vs the better baseline | 83.0 vs visible 80.0, +3.0: " \
           "**supported (Holm-adjusted p = " in block


def test_a_novel_set_holding_a_training_class_is_refused(tmp_path):
    folder = demo_folder(tmp_path, 0, novel=(1.0, 1.0, [("pybullet_mug", "pybullet_data/objects/mug.urdf")]))
    with pytest.raises(InputError, match="data/novel: holds pybullet_mug, not of the set's classes"):
        results.collect([folder], GroupSplit(choice_seeds=(0,)))
    assert json.loads((folder / "eval/novel-lacnet.json").read_text())["instance"]["miou_full"] == 81.0


def add_depth_cut_reports(folder, *, full: float, occ: float, good: int, code: dict | None = None) -> None:
    """The held-out and grasp reports of the depth-cut hull in a fixture folder, as
    ``benchmarks.later_baselines`` writes them (made by the code ``code`` where given)."""
    from results_fixtures import evaluation, heldout_keys, replay, write
    settings = {"settings": {"code": code}} if code else {}
    write(folder / "eval/convex-hull-depth.json", {**evaluation(full, occ, heldout_keys()), **settings})
    write(folder / "grasp/convex-hull-depth.json", {**replay(good), **settings})


def test_a_baseline_added_later_is_compared_with_and_named_with_the_code_that_scored_it(tmp_path):
    later = {**CODE, "source_digest": "sha256:" + "c" * 64}
    folders = [demo_folder(tmp_path, s, code=CODE) for s in (811, 823)]
    for folder in folders:  # stronger than both on mIoU full (71 > 70): LAC-Net's lead there is +1, not +2
        add_depth_cut_reports(folder, full=71.0, occ=19.0, good=4, code=later)
    record = results.collect(folders, GroupSplit(choice_seeds=()))
    claims = {c["id"]: c for c in record["groups"][0]["claims"]}
    assert list(claims) == ["heldout/miou_full", "heldout/miou_occ", "grasp/convex-hull", "grasp/convex-hull-depth",
                            "grasp/visible"]
    assert claims["heldout/miou_full"]["against"] == "convex-hull-depth" and claims["heldout/miou_full"]["leads"] == [
        1.0, 1.0]
    assert claims["heldout/miou_occ"]["against"] == "convex-hull"  # 20 > 19: the plain hull stays the better one
    assert claims["grasp/convex-hull-depth"]["leads"] == [1, 1]
    page = results.page(record)
    assert ("| depth-cut hull 1 cm full / occ | LAC-Net full / occ | Good: visible / convex hull / "
            "depth-cut hull 1 cm / LAC-Net / GT |") in page
    assert ("Reports made after the runs, by other code, from the runs' own scenes and checkpoints: "
            "depth-cut hull 1 cm of seeds 811, 823 (source digest cccccccccccc).") in page
    assert "| Good grasps vs the depth-cut hull 1 cm centre | 5.0 vs depth-cut hull 1 cm centre 4.0, +1.0" in \
        results.readme_block(record)
    own = demo_folder(tmp_path / "own", 811, code=CODE)
    add_depth_cut_reports(own, full=71.0, occ=19.0, good=4, code=CODE)
    assert "Reports made after the runs" not in results.page(results.collect([own], GroupSplit(choice_seeds=())))


def test_runs_with_reports_of_different_baselines_are_refused(tmp_path):
    folders = [demo_folder(tmp_path, s) for s in (811, 823)]
    add_depth_cut_reports(folders[0], full=71.0, occ=19.0, good=4)
    with pytest.raises(InputError, match="demo-811: visible, convex-hull, convex-hull-depth, lacnet, .*demo-823: "
                                         "visible, convex-hull, lacnet, .*python -m benchmarks.later_baselines"):
        results.collect(folders, GroupSplit(choice_seeds=()))
