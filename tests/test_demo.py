"""`amodal demo --quick` runs every stage on tiny data and writes the report; a rerun of the same
job reuses it, another job into its folder is refused; a changed segmenter makes its detections
recomputed; benchmarks.demo_seeds reads its folder and benchmarks.results makes the results page of it;
benchmarks.text_targets replays every held-out target of it."""
import json

import pytest
import torch
from real_fixtures import toy_frames, write_panel

from amodal.cli import main
from amodal.demo.chain import CHAIN, DETECTED_VISIBLE, detections_file
from amodal.evaluation.baselines import DEPTH_TOLERANCE_M
from benchmarks import text_targets
from benchmarks.demo_seeds import GroupSplit, figure, read_run, set_figures, table


@pytest.fixture(scope="module")
def quick_demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("quick")
    out, panel = root / "demo", write_panel(root / "panel", toy_frames(2))
    assert main(["demo", "--out", str(out), "--quick", "--real", str(panel)]) == 0
    return out


def test_quick_demo_writes_the_report(quick_demo):
    out = quick_demo
    report = (out / "report.md").read_text()
    for heading in ("## Settings", "## Held-out evaluation", "## Grasp replay", "## The paper's claims at this scale"):
        assert heading in report
    assert "| setting | value |\n|---|---|\n| training scenes | 3 |\n" in report
    assert "| objects per scene | 2 to 3 |" in report and "DemoPlan(" not in report
    assert "| segmenter training steps | 2 |" in report
    stages = json.loads((out / "stages.json").read_text())
    assert list(stages) == [f"[{i}/6]" for i in range(1, 7)]
    assert "| seed | 0 |" in report and "| cpu isa | " in report and "| amp | " in report
    assert f"| torch | {torch.__version__} |" in report
    assert f"| minutes, stage 2/6 | {stages['[2/6]']:.1f} |" in report
    for method in ("visible (baseline)", "convex hull (baseline)", "LAC-Net (cpu-small)"):
        assert f"| {method} |" in report
        assert f"| {method} | segmenter |" in report and f"| {method} | ground truth |" in report
    assert "## From raw frames: segmenter -> LAC-Net -> grasp" in report
    assert "## Real frames" in report and (out / "eval/real-frames.json").exists()
    assert "| grasp points | Good | Poor | Fail | Wrong object | trials |" in report
    assert (out / "segment/checkpoint.pt").exists() and (out / "segment/heldout-detections.npz").exists()
    for name in ("samples", "loss", "grasps"):
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "run/checkpoint.pt").exists()
    page = (out / "report.html").read_text()
    assert '<a href="browse/index.html">' in page and '<img src="figures/samples.png"' in page
    assert "<th>method</th>" in page and (out / "browse/index.html").exists()
    assert (out / "browse/data/instances.js").exists(), "the browser shows LAC-Net's per-instance results"


def test_the_demo_s_lacnet_masks_are_cut_by_depth_wherever_it_uses_them(quick_demo):
    out = quick_demo
    assert json.loads((out / "demo.json").read_text())["prediction"]["lacnet_depth_cut"] is True
    for name in ("eval/lacnet.json", "eval/detected-lacnet.json", "grasp/lacnet.json", f"grasp/target-{CHAIN}.json"):
        settings = json.loads((out / name).read_text())["settings"]
        assert settings["depth_cut_m"] == DEPTH_TOLERANCE_M, name
    for name in ("eval/visible.json", "grasp/convex-hull.json", f"grasp/target-{DETECTED_VISIBLE}.json"):
        assert "depth_cut_m" not in json.loads((out / name).read_text())["settings"], name
    assert json.loads((out / "eval/real-frames.json").read_text())["settings"]["lacnet_depth_cut"] is True
    assert "LAC-Net's masks are cut by depth wherever this demo uses them" in (out / "report.md").read_text()


def test_the_same_job_resumes_and_another_is_refused(quick_demo, capsys):
    out = quick_demo
    saved = {p: p.stat().st_mtime_ns
             for p in sorted((out / "eval").glob("*.json")) + sorted((out / "grasp").glob("*.json"))}
    before = (out / "report.md").read_text()
    assert main(["demo", "--out", str(out), "--quick", "--real", str(out.parent / "panel")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in saved} == saved, "every report of the job is reused"
    settings = before.index("## Held-out evaluation")
    assert (out / "report.md").read_text()[settings:] == before[settings:]
    for args, differs in ((["--quick", "--seed", "2"], "seed: 0 -> 2"), ([], "quick: True -> False"),
                          (["--quick", "--segmenter-steps", "5"], "chain_plan.segment_steps: 2 -> 5"),
                          (["--quick", "--object-size", "1:1.5"], "plan.object_size: [1.0, 1.0] -> [1.0, 1.5]")):
        assert main(["demo", "--out", str(out), *args]) == 2
        err = capsys.readouterr().err
        assert f"{out}: holds a different demo job" in err and differs in err


def test_a_changed_segmenter_makes_its_detections_recomputed(quick_demo, tmp_path):
    out = quick_demo
    segmenter, heldout = out / "segment/checkpoint.pt", out / "data/heldout/manifest.json"
    found = out / "segment/heldout-detections.npz"
    made = found.stat().st_mtime_ns
    assert detections_file(segmenter, heldout) == found and found.stat().st_mtime_ns == made
    changed = tmp_path / "segment" / "checkpoint.pt"
    changed.parent.mkdir()
    payload = torch.load(segmenter, weights_only=False)
    name = next(iter(payload["model"]))
    payload["model"][name] = payload["model"][name] + 1.0
    torch.save(payload, changed)
    (changed.parent / found.name).write_bytes(found.read_bytes())
    (changed.parent / "heldout-detections.json").write_text((out / "segment/heldout-detections.json").read_text())
    copied = (changed.parent / found.name).stat().st_mtime_ns
    assert detections_file(changed, heldout) == changed.parent / found.name
    assert (changed.parent / found.name).stat().st_mtime_ns != copied, "the detections were made again"
    record = json.loads((changed.parent / "heldout-detections.json").read_text())
    assert record["segmenter_sha256"] != json.loads(
        (out / "segment/heldout-detections.json").read_text())["segmenter_sha256"]


def test_the_seed_benchmarks_read_the_demo_folder(quick_demo, capsys):
    out = quick_demo
    runs = [read_run(out)]
    assert runs[0]["miou"]["lacnet"]["miou_full"] == pytest.approx(
        json.loads((out / "eval/lacnet.json").read_text())["instance"]["miou_full"])
    assert table(set_figures(runs)).splitlines()[-1].startswith("| mean +- sd | ")
    # another method's reports in the same folder stand in for LAC-Net's with --lacnet NAME
    assert main(["eval", str(out / "data/heldout"), "--method", "convex-hull",
                 "--out", str(out / "eval/other.json")]) == 0
    (out / "grasp/other.json").write_text((out / "grasp/convex-hull.json").read_text())
    other = read_run(out, "other")
    assert other["miou"]["lacnet"] == runs[0]["miou"]["convex-hull"]
    assert other["good"]["lacnet"] == runs[0]["good"]["convex-hull"]
    capsys.readouterr()
    text_targets.main([str(out)])
    printed = capsys.readouterr().out
    every = json.loads((out / "grasp/all-targets-chain.json").read_text())
    first = json.loads((out / "grasp/target-chain.json").read_text())
    assert len(every["trials"]) > len(first["trials"]) and (out / "grasp/all-targets-detected-visible.json").exists()
    assert f"| {out} | {len(every['trials'])} | " in printed and "| pooled | " in printed


def target_trial(key: tuple, outcome: str, occluded: float, named: bool = True) -> dict:
    """A text-target trial as benchmarks.text_targets reads it (key prefixed with the seed), the
    detections naming the target or nothing."""
    return {"key": key, "instance_id": 1, "outcome": outcome, "occluded_rate": occluded,
            "detection": 0 if named else None, "detection_instance_id": 1 if named else None}


def test_text_targets_pool_the_runs_and_count_the_hidden_named_targets():
    def run(seed, chain_outcome, visible_outcome):
        rows = {}
        for source, outcome in ((text_targets.CHAIN, chain_outcome), (text_targets.DETECTED_VISIBLE, visible_outcome)):
            rows[source] = [target_trial((seed, "a"), outcome, 0.5), target_trial((seed, "b"), "Good", 0.1),
                            target_trial((seed, "c"), "Fail", 0.6, named=False)]
        return rows
    lines = text_targets.table([("r0", run(0, "Good", "Fail")), ("r1", run(10, "Good", "Poor")),
                                ("r2", run(20, "Fail", "Good"))]).splitlines()
    assert len(lines) == 6
    assert lines[2] == "| r0 | 3 | 2 / 1 | 1 / 0 | 1 | 1 | 1 / 0 | 1 / 0 | 1 |"
    assert lines[4] == "| r2 | 3 | 1 / 2 | 0 / 1 | 1 | 1 | 0 / 1 | 0 / 1 | 1 |"
    assert lines[5] == "| pooled | 9 | 5 / 4 | 2 / 1 | 1 | 3 | 2 / 1 | 2 / 1 | 1 |"
    # two runs' image "a" as two views of one scene: one object, the chain Good in one view, the
    # visible centre in the other, is a tie, not one win each
    both = [("r0", run(0, "Good", "Fail")), ("r1", run(10, "Poor", "Good"))]
    assert text_targets.table(both).splitlines()[-1] == "| pooled | 6 | 3 / 3 | 1 / 1 | 1 | 2 | 1 / 1 | 1 / 1 | 1 |"
    pooled = text_targets.table(both, {(0, "a"): "one", (10, "a"): "one"}).splitlines()[-1]
    assert pooled == "| pooled | 6 | 3 / 3 | 0 / 0 | 1 | 2 | 1 / 1 | 0 / 0 | 1 |"


def test_the_novel_class_set_and_the_results_page_come_from_the_demo_folder(quick_demo, tmp_path, capsys):
    from benchmarks import results, unseen_classes
    out = quick_demo
    before = results.page(results.collect([out], GroupSplit(choice_seeds=(0,))))
    assert "## Seeds that chose the recipe (0)" in before and "**one seed: no test over seeds**" in before
    assert "Not measured for these seeds: `python -m benchmarks.unseen_classes" in before
    assert f"The runs are of recipe `{read_run(out)['recipe']}`" in before
    stages = json.loads((out / "stages.json").read_text())
    assert f"| 0 | {' | '.join(f'{stages[n]:.1f}' for n in sorted(stages))} | {sum(stages.values()):.1f} |" in before
    assert unseen_classes.main([str(out), "--scenes", "1"]) == 0
    printed = capsys.readouterr().out
    novel = json.loads((out / "data/novel/manifest.json").read_text())
    assert set(novel["stats"]["categories"]) <= set(unseen_classes.NOVEL_CLASSES)
    lacnet_report = json.loads((out / "eval/novel-lacnet.json").read_text())
    assert lacnet_report["settings"]["depth_cut_m"] == DEPTH_TOLERANCE_M, "as the demo's own evaluation"
    lacnet = lacnet_report["instance"]
    assert f"/ {figure(lacnet['miou_occ'])} |" in printed and "The shapes no training scene has: " in printed
    page, readme = tmp_path / "RESULTS.md", tmp_path / "README.md"
    readme.write_text(f"{results.RESULTS_BEGIN}\n{results.RESULTS_END}\n")
    assert results.main(["--choice-seeds", "0", str(out), "--json", str(tmp_path / "results.json"),
                         "--out", str(page), "--readme", str(readme)]) == 0
    text = page.read_text()
    assert "### The shapes no training scene has" in text and f"{lacnet['miou_full']:.1f}" in text
    assert text.count("## ") >= 4 and "Not measured" not in text


def test_a_baseline_added_later_gets_the_demo_s_reports_of_it_and_nothing_else_changes(quick_demo, capsys):
    from benchmarks import later_baselines
    out = quick_demo
    made = {name: json.loads((out / name).read_text()) for name in
            ("eval/convex-hull-depth.json", "grasp/convex-hull-depth.json")}
    for name in made:
        (out / name).unlink()
    kept = {p: p.stat().st_mtime_ns for pattern in later_baselines.REPORTS for p in out.glob(pattern)}
    assert later_baselines.main([str(out)]) == 0
    assert capsys.readouterr().out == f"{out}: eval/convex-hull-depth.json, grasp/convex-hull-depth.json\n"
    for name, report in made.items():
        again = json.loads((out / name).read_text())
        assert again.get("instance", again.get("table")) == report.get("instance", report.get("table"))
    assert {p: p.stat().st_mtime_ns for p in kept} == kept
    assert later_baselines.main([str(out)]) == 0
    assert "every baseline already has its reports" in capsys.readouterr().out
    assert later_baselines.main([str(out / "data")]) == 2
    assert "no report.md; is it a finished `amodal demo --out` folder?" in capsys.readouterr().err
