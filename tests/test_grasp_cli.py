"""``amodal grasp points|replay`` on tiny manifests, and bad input refused in one line (exit 2)."""
import json

import cv2
import pytest
from grasp_fixtures import box_sample, plain_sample, write_manifest

import amodal.grasp
from amodal.cli import main


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    root = tmp_path_factory.mktemp("generated")
    return write_manifest(root / "boxes", [box_sample(root, key="box0"),
                                           box_sample(root, position=(-0.05, -0.06), yaw=2.0, key="box1")],
                          objects_dir=root / "objects")


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("plain") / "real", [plain_sample()])


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: ")
    return err[0]


def test_replay_prints_the_table_and_writes_the_report(generated, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AMODAL_CACHE", str(generated.parent.parent / "cache"))
    out = tmp_path / "report.json"
    assert main(["grasp", "replay", str(generated), "--masks", "gt-amodal", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| box | 2 | 0 | 0 | 2 |" in text and "| **total** | 2 | 0 | 0 | 2 |" in text
    assert json.loads(text.strip().splitlines()[-1])["table"]["total"] == {"Good": 2, "Poor": 0, "Fail": 0}
    report = json.loads(out.read_text())
    assert report["settings"]["masks"] == "gt-amodal" and report["settings"]["trials"] == 2
    assert report["settings"]["foam_physics"] == "local" and report["settings"]["foam"]["window"] == 0.1
    assert [t["key"] for t in report["trials"]] == ["box0", "box1"]
    off = tmp_path / "off.json"
    assert main(["grasp", "replay", str(generated), "--masks", "gt-amodal", "--foam-physics", "off",
                 "--out", str(off)]) == 0
    assert "foam physics off" in capsys.readouterr().out
    assert json.loads(off.read_text())["settings"]["foam_physics"] == "off"

    def my_ground_truth(sample, visible_masks):
        return sample.amodal_masks.copy()

    mine = amodal.grasp.replay(generated, my_ground_truth)
    assert mine["settings"]["masks"] == "my_ground_truth" and mine["table"] == report["table"]
    fields = ("key", "outcome", "region", "pixel", "rise")
    assert [{f: t[f] for f in fields} for t in mine["trials"]] == [{f: t[f] for f in fields} for t in report["trials"]]


def test_replay_records_a_video_of_the_trials(generated, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AMODAL_CACHE", str(generated.parent.parent / "cache"))
    video = tmp_path / "trials.avi"
    assert main(["grasp", "replay", str(generated), "--masks", "visible", "--trials", "1",
                 "--gui-video", str(video)]) == 0
    assert "| **total** | 1 | 0 | 0 | 1 |" in capsys.readouterr().out
    capture = cv2.VideoCapture(str(video))
    frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, frame = capture.read()
    assert ok and frame.shape == (360, 480, 3) and frames > 20


def test_points_on_data_without_provenance(plain, tmp_path, capsys):
    out = tmp_path / "points.json"
    assert main(["grasp", "points", str(plain), "--masks", "visible", "--out", str(out)]) == 0
    assert "| bar | 0 | 1 | 0 | 0 | 1 |" in capsys.readouterr().out   # the visible half's centre is in B
    point = json.loads(out.read_text())["points"][0]
    assert point["region"] == "B" and point["pixel"] == pytest.approx([34.5, 49.5])
    assert point["point_camera"] == pytest.approx([(34.5 - 59.5) * 0.65 / 100, (49.5 - 44.5) * 0.65 / 100, 0.65])
    assert "point_world" not in point and point["error"] is None
    assert main(["grasp", "points", str(plain), "--masks", "gt-amodal"]) == 0
    assert "| bar | 1 | 0 | 0 | 0 | 1 |" in capsys.readouterr().out


def test_replay_refuses_data_without_provenance(plain, capsys):
    assert main(["grasp", "replay", str(plain), "--masks", "visible"]) == 2
    line = one_error_line(capsys)
    assert str(plain) in line and "image 'plain' has no scene provenance" in line


def test_no_trials_of_the_scene_kind(generated, capsys):
    assert main(["grasp", "replay", str(generated), "--masks", "visible", "--scene", "multi"]) == 2
    assert "no trials: no instance at least 0 occluded in an image of a multi-object scene" in one_error_line(capsys)
    assert main(["grasp", "replay", str(generated), "--masks", "visible", "--min-occluded", "0.3"]) == 2
    assert "no trials: no instance at least 0.3 occluded" in one_error_line(capsys)


def test_unknown_masks_and_bad_trials(plain, capsys):
    assert main(["grasp", "points", str(plain), "--masks", "amodal"]) == 2
    assert ("--masks 'amodal': neither a baseline (visible, convex-hull, convex-hull-depth, "
            "convex-hull-depth-5mm, gt-amodal) nor an "
            "existing" in one_error_line(capsys))
    assert main(["grasp", "replay", str(plain), "--masks", "visible", "--trials", "0"]) == 2
    assert "--trials 0: need >= 1" in one_error_line(capsys)


def test_replay_keeps_the_foam_in_a_store_that_a_later_replay_takes_it_from(tmp_path, capsys, monkeypatch):
    from foam_fixtures import buried_box_sample
    monkeypatch.setenv("AMODAL_CACHE", str(tmp_path / "cache"))
    manifest = write_manifest(tmp_path / "buried", [buried_box_sample(tmp_path, depth=0.03)],
                              objects_dir=tmp_path / "objects")
    store, reports = tmp_path / "foam", []
    for run in ("first", "later"):
        out = tmp_path / f"{run}.json"
        assert main(["grasp", "replay", str(manifest), "--masks", "gt-amodal", "--foam-store", str(store),
                     "--out", str(out)]) == 0
        reports.append([{k: v for k, v in t.items() if k != "seconds"} for t in json.loads(out.read_text())["trials"]])
    capsys.readouterr()
    assert len(list(store.glob("*.npz"))) == 1, "one scene, one entry"
    assert reports[0] == reports[1] and reports[0][0]["foam"]["bodies"] > 50
