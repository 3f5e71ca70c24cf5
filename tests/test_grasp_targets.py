"""Text targets: parsing "[colour] category", selecting the one detection a text names (or saying
there is none or more than one) by name or by a segmenter's class probabilities, ``each`` taking
only uniquely nameable objects, and replays on a real scene of three cartons (red, blue, red):
the named carton grasped, another one lifted (Wrong object), a missed detection, and the command
line's ``--target`` and ``--visible``."""
from __future__ import annotations

import json

import numpy as np
import pytest
from grasp_fixtures import write_manifest
from target_fixtures import cartons_sample

import amodal.grasp
from amodal.cli import main
from amodal.evaluation.baselines import visible
from amodal.evaluation.detections import Detections, DetectionsFile, ground_truth, write_detections
from amodal.grasp.runner import ReplayConfig, render_markdown
from amodal.grasp.targets import (
    AMBIGUOUS,
    NOT_FOUND,
    SELECTED,
    Target,
    detection_names,
    nameable,
    parse_target,
    select,
    select_detection,
)
from amodal.grasp.trial_selection import select_target_trials
from manifests import load
from manifests.errors import InputError

CATEGORIES = ["bowl", "power_drill"]


@pytest.fixture(scope="module")
def cartons(tmp_path_factory):
    """(sample, manifest path, cache folder) of the red, blue, red cartons."""
    root = tmp_path_factory.mktemp("cartons")
    sample = cartons_sample(root)
    return sample, write_manifest(root / "cartons", [sample], objects_dir=root / "objects"), root / "cache"


def detections_file(path, masks, ids=None):
    """A detections file for the cartons image holding ``masks``, all of class box."""
    n = len(masks)
    write_detections(path, {"cartons": Detections(np.asarray(masks), ["box"] * n, np.ones(n, np.float32),
                                                  None if ids is None else np.asarray(ids))})
    return path


def test_parse_colour_and_category():
    assert parse_target("blue bowl", CATEGORIES) == Target("blue", "bowl")
    assert parse_target("  Grey  power drill ", CATEGORIES) == Target("gray", "power_drill")
    assert parse_target("power_drill", CATEGORIES) == Target(None, "power_drill")
    assert str(Target("blue", "bowl")) == "blue bowl"


@pytest.mark.parametrize("text, problem", [
    ("", "empty"), ("cyan bowl", "'cyan' is not a colour and 'cyan_bowl' not a category"),
    ("blue spoon", "no category 'spoon' in the dataset"), ("blue", "no category after the colour")])
def test_unparseable_targets_name_the_palette_and_the_categories(text, problem):
    with pytest.raises(InputError) as err:
        parse_target(text, CATEGORIES)
    message = str(err.value)
    assert problem in message and "\n" not in message
    assert "black, white, gray, red, orange, yellow, green, blue, purple, pink, brown" in message
    assert "a category of bowl, power_drill" in message


def test_selection_outcomes_are_values():
    names = [("red", "box"), ("blue", "box"), ("red", "box"), ("blue", "bowl")]
    chosen = select(Target("blue", "box"), names)
    assert chosen.status == SELECTED and chosen.index == 1
    assert select(Target("green", "box"), names).status == NOT_FOUND
    ambiguous = select(Target("red", "box"), names)
    assert ambiguous.status == AMBIGUOUS and ambiguous.index is None and ambiguous.matches == (0, 2)
    assert select(Target(None, "bowl"), names).index == 3
    assert select(Target(None, "box"), names).status == AMBIGUOUS
    assert nameable(names) == [1, 3]


def brick_detections(sample, box_probs):
    """The cartons' masks detected as bricks (no ids), with probability ``box_probs`` of box."""
    probs = np.asarray(box_probs, np.float32)
    return Detections(sample.visible_masks, ["brick"] * 3, np.ones(3, np.float32),
                      class_probs=np.stack([1 - probs, probs], axis=1), classes=["brick", "box"])


def test_class_probabilities_find_a_target_ranked_below_another_category(cartons):
    sample, _, _ = cartons
    found = brick_detections(sample, [0.2, 0.3, 0.2])
    names = detection_names(found, sample)
    assert select(Target("blue", "box"), names).status == NOT_FOUND            # top labels: all bricks
    chosen = select_detection(Target("blue", "box"), found, names)
    assert (chosen.status, chosen.index, chosen.matches) == (SELECTED, 1, (1,))
    assert select_detection(Target(None, "box"), found, names).index == 1
    tie = select_detection(Target("red", "box"), found, names)
    assert (tie.status, tie.index, tie.matches) == (AMBIGUOUS, None, (0, 2))
    assert select_detection(Target("red", "box"), brick_detections(sample, [0.2, 0.3, 0.1]), names).index == 0
    assert select_detection(Target("green", "box"), found, names).status == NOT_FOUND
    assert select_detection(Target("blue", "bowl"), found, names).status == NOT_FOUND
    assert select_detection(Target("blue", "box"), brick_detections(sample, [0, 0, 0]), names).status == NOT_FOUND


def test_detections_are_named_from_records_or_pixels(cartons):
    sample, _, _ = cartons
    truth = ground_truth(sample)
    assert detection_names(truth, sample) == [("red", "box"), ("blue", "box"), ("red", "box")]
    unmatched = Detections(truth.masks, ["box", "brick", "box"], truth.scores)     # no ids: pixels, own classes
    assert detection_names(unmatched, sample) == [("red", "box"), ("blue", "brick"), ("red", "box")]


def test_each_picks_only_uniquely_named_objects(cartons):
    _, manifest, _ = cartons
    ds = load(manifest)
    assert select_target_trials(ds, "each", "multi", None) == [(0, 1, Target("blue", "box"))]
    assert select_target_trials(ds, "blue box", "any", None) == [(0, 1, Target("blue", "box"))]
    assert select_target_trials(ds, "red box", "multi", None) == []          # two red boxes: no one object
    assert select_target_trials(ds, "each", "single", None) == []


def test_the_named_object_is_grasped(cartons):
    _, manifest, cache = cartons
    report = amodal.grasp.replay(manifest, visible,
                                 ReplayConfig(scene="multi", target="blue box", cache_dir=str(cache)))
    trial = report["trials"][0]
    assert report["table"]["total"] == {"Good": 1, "Poor": 0, "Fail": 0, "Wrong object": 0}
    assert trial["instance_id"] == 2 and trial["target"] == "blue box" and trial["detection"] == 1
    assert trial["detection_instance_id"] == 2 and "lifted_object" not in trial
    assert report["settings"]["target"] == "blue box" and report["settings"]["visible"] == "gt"
    assert "| box | 1 | 0 | 0 | 0 | 1 |" in render_markdown(report)


def test_a_detection_of_another_object_lifts_the_wrong_object(cartons, tmp_path):
    sample, manifest, cache = cartons
    wrong = DetectionsFile(detections_file(tmp_path / "wrong.npz", sample.visible_masks[[0]], ids=[2]))
    report = amodal.grasp.replay(manifest, visible,
                                 ReplayConfig(scene="multi", target="blue box", cache_dir=str(cache)), visible=wrong)
    trial = report["trials"][0]
    assert trial["outcome"] == "Wrong object" and trial["lifted_object"] == 0 and trial["region"] is None
    assert trial["reason"] == "held object 0 (a box), not the target"
    assert report["settings"]["visible"] == str(wrong.path)
    assert report["settings"]["visible_source"] == {"visible": str(wrong.path)}


def test_targets_not_found_or_ambiguous_among_the_detections(cartons, tmp_path):
    sample, manifest, cache = cartons
    config = ReplayConfig(scene="multi", target="blue box", cache_dir=str(cache))
    reds = DetectionsFile(detections_file(tmp_path / "reds.npz", sample.visible_masks[[0, 2]]))
    blue = sample.visible_masks[1]
    halves = np.stack([blue, blue]) & (np.arange(blue.shape[1]) < np.flatnonzero(blue.any(0)).mean())[None, None]
    halves[1] = blue & ~halves[0]
    split = DetectionsFile(detections_file(tmp_path / "split.npz", halves))
    for source, reason, matches in ((reds, "target not found", []), (split, "target ambiguous", [0, 1])):
        trial = amodal.grasp.replay(manifest, visible, config, visible=source)["trials"][0]
        assert (trial["outcome"], trial["reason"], trial["matches"]) == ("Fail", reason, matches)


def test_a_target_found_by_class_probability_is_grasped(cartons, tmp_path):
    sample, manifest, cache = cartons
    path = tmp_path / "bricks.npz"
    write_detections(path, {"cartons": brick_detections(sample, [0.2, 0.3, 0.2])})
    report = amodal.grasp.replay(manifest, visible,
                                 ReplayConfig(scene="multi", target="blue box", cache_dir=str(cache)),
                                 visible=DetectionsFile(path))
    trial = report["trials"][0]
    assert (trial["outcome"], trial["detection"], trial["matches"]) == ("Good", 1, [1])


def test_a_missed_instance_is_not_detected(cartons, tmp_path):
    sample, manifest, cache = cartons
    reds = DetectionsFile(detections_file(tmp_path / "reds.npz", sample.visible_masks[[0, 2]]))
    report = amodal.grasp.replay(manifest, visible, ReplayConfig(scene="multi", cache_dir=str(cache)), visible=reds)
    assert [(t["outcome"], t["reason"], t["detection"]) for t in report["trials"]] == [
        ("Good", "", 0), ("Fail", "not detected", None), ("Good", "", 1)]
    assert report["table"]["total"] == {"Good": 2, "Poor": 0, "Fail": 1}


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: ")
    return err[0]


def test_command_line_targets_and_visible_files(cartons, tmp_path, capsys, monkeypatch):
    sample, manifest, cache = cartons
    monkeypatch.setenv("AMODAL_CACHE", str(cache))
    out = tmp_path / "report.json"
    assert main(["grasp", "replay", str(manifest), "--masks", "visible", "--target", "blue box",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "target 'blue box'" in text and "| class | Good | Poor | Fail | Wrong object | trials |" in text
    assert json.loads(text.strip().splitlines()[-1])["table"]["total"] == {"Good": 1, "Poor": 0, "Fail": 0,
                                                                          "Wrong object": 0}
    assert json.loads(out.read_text())["settings"]["scene"] == "multi"
    reds = detections_file(tmp_path / "reds.npz", sample.visible_masks[[0, 2]])
    assert main(["grasp", "points", str(manifest), "--masks", "visible", "--visible", str(reds),
                 "--out", str(out)]) == 0
    assert f"(fed the visible masks of {reds})" in capsys.readouterr().out
    points = json.loads(out.read_text())
    assert [p["error"] for p in points["points"]] == [None, "not detected", None]
    assert points["settings"]["visible"] == str(reds)


@pytest.mark.parametrize("args, message", [
    (["--target", "cyan box"], "--target 'cyan box': 'cyan' is not a colour"),
    (["--target", "red bowl"], "--target 'red bowl': no category 'bowl' in the dataset"),
    (["--visible", "missing.npz"], "--visible 'missing.npz': neither gt, segmenter:CKPT")])
def test_command_line_refuses_bad_targets_in_one_line(cartons, args, message, capsys):
    _, manifest, _ = cartons
    assert main(["grasp", "replay", str(manifest), "--masks", "visible", *args]) == 2
    assert message in one_error_line(capsys)
