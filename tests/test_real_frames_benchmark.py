"""The real-frames benchmark: visible recall / precision of the segmenter on a panel, LAC-Net against
the baselines on its occluded versions, and the demo's section of the same figures."""
import contextlib
import io
import json

import numpy as np
import pytest
from convert_fixtures import run_cli
from lacnet_fixtures import one_thread  # noqa: F401
from real_fixtures import LABELS_NOTE, toy_frames, write_demo, write_panel

import manifests
from amodal.demo.real_frames import REPORT, demo_panel_report, labels_note, segmenter_scores
from amodal.demo.report_real import real_section
from amodal.evaluation.detections import ground_truth
from amodal.evaluation.visible_recall import recall_precision
from benchmarks.real_frames import main


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("realframes")
    return write_demo(root / "demo"), write_panel(root / "panel", toy_frames(2))


def disc(h, w, cy, cx, r):
    yy, xx = np.mgrid[:h, :w]
    return (yy - cy) ** 2 + (xx - cx) ** 2 <= r ** 2


def test_matching_counts_hits_at_iou_one_half():
    labels = np.stack([disc(40, 60, 10, 10, 6), disc(40, 60, 25, 40, 8), disc(40, 60, 30, 10, 5)])
    same = recall_precision(labels, labels)
    assert same == {"labels": 3, "detections": 3, "hits": 3, "recall": 1.0, "precision": 1.0}
    shrunk = disc(40, 60, 25, 40, 4)                           # IoU 1/4 with label 1: no hit
    extra = disc(40, 60, 5, 50, 3)                             # matches nothing
    found = np.stack([labels[0], shrunk, extra, np.zeros((40, 60), bool)])   # the empty mask is left out
    scores = recall_precision(found, labels)
    assert scores == {"labels": 3, "detections": 3, "hits": 1, "recall": 1 / 3, "precision": 1 / 3}
    assert recall_precision(np.zeros((0, 40, 60), bool), labels)["precision"] is None


def test_labels_as_detections_score_full_marks(setup, tmp_path):
    _, panel = setup
    assert run_cli("convert", "rgbd-folder", panel, "--out", tmp_path / "frames") == 0
    scores = segmenter_scores(ground_truth, manifests.load(tmp_path / "frames"))
    assert [r["key"] for r in scores["frames"]] == ["frame0", "frame1"]
    assert all(r["recall"] == r["precision"] == r["f75"] == 100.0 for r in scores["frames"])
    assert scores["panel"]["hits"] == scores["panel"]["labels"] == sum(r["labels"] for r in scores["frames"])
    assert labels_note(panel) == LABELS_NOTE + "\nOne label per shape."


@pytest.fixture(scope="module")
def benchmark(setup, tmp_path_factory):
    """``python -m benchmarks.real_frames DEMO PANEL --out FILE``: (its exit status, the report, what it printed)."""
    demo, panel = setup
    root = tmp_path_factory.mktemp("benchmark")
    out = root / "real.json"
    capture = io.StringIO()
    with contextlib.redirect_stdout(capture):
        code = main([str(demo), str(panel), "--out", str(out), "--work", str(root / "work")])
    return code, json.loads(out.read_text()), capture.getvalue()


def test_the_benchmark_runs_end_to_end(benchmark):
    code, report, printed = benchmark
    assert code == 0
    assert report["settings"]["frames"] == 2 and report["settings"]["occluded"]["images"] > 0
    panel_row = report["segmenter"]["panel"]
    assert panel_row["labels"] == report["settings"]["objects"] and 0 <= panel_row["hits"] <= panel_row["labels"]
    assert set(report["amodal"]) == {"visible", "convex-hull", "convex-hull-depth", "convex-hull-depth-5mm", "lacnet"}
    assert "| depth-cut hull 1 cm (baseline) |" in printed and "| depth-cut hull 0.5 cm (baseline) |" in printed
    visible = report["amodal"]["visible"]
    assert visible["occluded_instances"] > 0 and visible["miou_occ"] == 0.0   # the visible mask completes nothing
    assert "## Real frames" in printed and "| **panel** |" in printed and f"> {LABELS_NOTE}\n" in printed
    for scores in report["amodal"].values():
        groups = scores["by_group"]
        assert list(groups) == ["covered", "free", "hidden_in_frame"]
        assert sum(g["instances"] for g in groups.values()) == scores["instances"]
        assert groups["covered"]["instances"] == groups["covered"]["occluded_instances"] == scores["occluded_instances"]
        assert groups["free"]["occluded_instances"] == groups["hidden_in_frame"]["occluded_instances"] == 0
    assert visible["by_group"]["free"]["miou_full"] == 100.0   # amodal = visible where nothing was pasted
    assert f"| not covered, outline free ({report['amodal']['visible']['by_group']['free']['instances']}) |" in printed


def test_the_demo_section_has_the_benchmark_figures(setup, benchmark):
    demo, panel = setup
    report = demo_panel_report(demo, panel)
    assert json.loads((demo / REPORT).read_text()) == json.loads(json.dumps(report))
    for part in ("segmenter", "amodal"):
        assert json.loads(json.dumps(report[part])) == benchmark[1][part]
    assert real_section(report) == real_section(benchmark[1])
    assert (demo / "real/occluded/manifest.json").exists()


def test_demo_refuses_a_bad_panel_before_any_work(tmp_path, capsys):
    assert run_cli("demo", "--out", tmp_path / "demo", "--quick", "--real", tmp_path / "nowhere") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"amodal: error: {tmp_path / 'nowhere'}: no such folder"]
    assert not (tmp_path / "demo").exists()
