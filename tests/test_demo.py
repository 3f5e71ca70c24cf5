"""`amodal demo --quick` runs every stage on tiny data and writes the report; a rerun reuses it."""
import time

from amodal.cli import main


def test_quick_demo_writes_the_report_and_resumes(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    report = (out / "report.md").read_text()
    for heading in ("## Held-out evaluation", "## Grasp replay", "## The paper's claims at this scale"):
        assert heading in report
    for method in ("visible (baseline)", "convex hull (baseline)", "LAC-Net (cpu-small)"):
        assert f"| {method} |" in report
    for name in ("samples", "loss", "grasps"):
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "run/checkpoint.pt").exists()
    before = (out / "eval/lacnet.json").stat().st_mtime_ns
    started = time.perf_counter()
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    assert (out / "eval/lacnet.json").stat().st_mtime_ns == before
    assert time.perf_counter() - started < 60
    assert "wrote" in capsys.readouterr().out
