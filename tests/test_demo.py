"""`amodal demo --quick` runs every stage on tiny data and writes the report; a rerun of the same
job reuses it, another job into its folder is refused; a changed segmenter makes its detections
recomputed; benchmarks.demo_seeds reads its folder and judges claims over seeds;
benchmarks.text_targets replays every held-out target of it."""
import json

import pytest
import torch
from real_fixtures import toy_frames, write_panel

from amodal.cli import main
from amodal.demo.chain import detections_file
from benchmarks import text_targets
from benchmarks.demo_seeds import FROZEN_RECIPE, groups, read_run, table, verdicts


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
    for args, differs in ((["--quick", "--seed", "2"], "seed: 0 -> 2"), ([], "quick: True -> False")):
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
    assert table(runs).splitlines()[-1].startswith("| mean +- sd | ")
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


def fake_run(seed: int, lacnet: float, hull: float, recipe: str = FROZEN_RECIPE) -> dict:
    """A run as benchmarks.demo_seeds.read_run returns it: mIoU full and occ both set, 5 scenes of
    two views with two instances each scoring those values."""
    miou = {"visible": {"miou_full": 50.0, "miou_occ": 0.0}, "convex-hull": {"miou_full": hull, "miou_occ": hull},
            "lacnet": {"miou_full": lacnet, "miou_occ": lacnet}}
    keys = [(seed, f"s{k // 2}_v{k % 2}") for k in range(10)]
    rows = {m: [{"key": key, "instance_id": i, "iou_full": v["miou_full"], "iou_occ": v["miou_occ"]}
                for key in keys for i in (1, 2)] for m, v in miou.items()}
    return {"seed": seed, "recipe": recipe, "miou": miou, "good": {}, "trials": [], "rows": {}, "instances": rows,
            "heldout_scenes": {key: (seed, key[1][:2]) for key in keys}, "grasp_scenes": {}}


def test_seed_claims_hold_when_the_one_sided_t_test_over_seeds_says_so():
    steady = [fake_run(s, 76.0 + d, 76.0) for s, d in zip((0, 10, 20), (1.0, 2.0, 3.0))]
    for line in verdicts(steady):      # mean 2, sd 1, n 3: t = 2 sqrt(3), p = (1 - t / sqrt(t^2 + 2)) / 2
        assert "one-sided paired t-test over 3 seeds t = 3.46, p = 0.037: **holds**" in line
        assert "interval +1.5 to +2.4 resampling 15 scenes" in line   # 5 scenes per seed, 4 instances each
    noisy = [fake_run(s, 76.0 + d, 76.0) for s, d in zip((0, 10, 20), (-3.0, 1.0, 5.0))]
    assert all("t = 0.43, p = 0.354: **not shown**" in line and "convex hull" in line for line in verdicts(noisy))
    behind = [fake_run(s, 70.0, 76.0) for s in (0, 10, 20)]
    assert all("lead -6.0" in line and "**not shown**" in line for line in verdicts(behind))


def test_seeds_that_chose_options_are_reported_apart_from_the_confirmation_seeds():
    runs = [fake_run(0, 78.0, 76.0), fake_run(811, 79.0, 76.0), fake_run(10, 77.0, 76.0)]
    (choice, first), (confirm, second) = groups(runs)
    assert [r["seed"] for r in first] == [0, 10] and [r["seed"] for r in second] == [811]
    assert choice == "Seeds that chose options (0, 10)" and confirm.endswith(f"recipe {FROZEN_RECIPE} (811)")
    with pytest.raises(SystemExit, match="not confirmation runs of the frozen recipe"):
        groups(runs + [fake_run(823, 79.0, 76.0, recipe="0" * 12)])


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
    before = results.page([out])
    assert "## Seeds that chose options (0)" in before and "(one seed: no test over seeds)" in before
    assert "Not measured for these seeds: `python -m benchmarks.unseen_classes" in before
    assert table([read_run(out)]) in before and f"recipe confirmed here is `{FROZEN_RECIPE}`" in before
    stages = json.loads((out / "stages.json").read_text())
    assert f"| 0 | {' | '.join(f'{stages[n]:.1f}' for n in sorted(stages))} | {sum(stages.values()):.1f} |" in before
    unseen_classes.main([str(out), "--scenes", "1"])
    printed = capsys.readouterr().out
    novel = json.loads((out / "data/novel/manifest.json").read_text())
    assert set(novel["stats"]["categories"]) <= set(unseen_classes.NOVEL_CLASSES)
    lacnet = json.loads((out / "eval/novel-lacnet.json").read_text())["instance"]
    assert f"/ {lacnet['miou_occ']:.1f} |" in printed and "Novel classes (" in printed
    page = tmp_path / "RESULTS.md"
    results.main([str(out), "--out", str(page)])
    text = page.read_text()
    assert "### Object classes no training scene has" in text and f"{lacnet['miou_full']:.1f}" in text
    assert text.count("## ") >= 4 and "Not measured" not in text
