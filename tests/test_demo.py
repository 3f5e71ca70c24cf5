"""`amodal demo --quick` runs every stage on tiny data and writes the report; a rerun reuses it."""
from amodal.cli import main


def test_quick_demo_writes_the_report_and_resumes(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    report = (out / "report.md").read_text()
    for heading in ("## Settings", "## Held-out evaluation", "## Grasp replay", "## The paper's claims at this scale"):
        assert heading in report
    assert "| setting | value |\n|---|---|\n| training scenes | 3 |\n" in report
    assert "| objects per scene | 2 to 3 |" in report and "DemoPlan(" not in report
    for method in ("visible (baseline)", "convex hull (baseline)", "LAC-Net (cpu-small)"):
        assert f"| {method} |" in report
        assert f"| {method} | segmenter |" in report and f"| {method} | ground truth |" in report
    assert "## From raw frames: segmenter -> LAC-Net -> grasp" in report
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
    before = (out / "eval/lacnet.json").stat().st_mtime_ns
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    assert (out / "eval/lacnet.json").stat().st_mtime_ns == before
    assert "wrote" in capsys.readouterr().out
