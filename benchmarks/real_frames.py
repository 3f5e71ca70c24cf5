"""The demo's segmenter and LAC-Net on real RGB-D frames (docs/REAL_FRAMES.md).

    python -m benchmarks.real_frames DEMO PANEL [--out FILE] [--work DIR] [--device cpu]

DEMO is a finished ``amodal demo`` folder (its ``segment/checkpoint.pt`` and ``run/checkpoint.pt``);
PANEL a folder of frames as ``amodal convert rgbd-folder`` reads it. The segmenter is scored
against the panel's visible labels (recall and precision at IoU >= 0.5, F@.75), LAC-Net and the
honest baselines on the panel's occluded versions (mIoU full / occ); the
tables are printed and the report (``amodal.demo.real_frames.panel_report``) is written as JSON
to FILE (default DEMO/eval/real-frames.json). The converted and occluded frames go to DIR
(default: a temporary folder, removed afterwards).
"""
from __future__ import annotations

import argparse
import logging
import sys
import tempfile
from pathlib import Path

from amodal.demo.real_frames import REPORT, panel_report
from amodal.demo.report_real import real_section
from manifests import atomic
from manifests.errors import InputError


def run(demo: Path, panel: Path, out: Path, work: Path | None, device: str) -> dict:
    """:func:`panel_report` into ``work`` (a temporary folder when None), written to ``out``."""
    if work is not None:
        report = panel_report(demo, panel, work, device=device)
    else:
        with tempfile.TemporaryDirectory(prefix="real-frames-") as tmp:
            report = panel_report(demo, panel, tmp, device=device)
    atomic.write_json(out, report)
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demo", type=Path, help="a finished `amodal demo --out` folder")
    parser.add_argument("panel", type=Path, help="a folder of real frames (<key>_rgb/_depth/_label.png + JSON)")
    parser.add_argument("--out", type=Path, default=None, help="the JSON report (default DEMO/eval/real-frames.json)")
    parser.add_argument("--work", type=Path, default=None,
                        help="keep the converted and occluded frames in this folder (default: a temporary one)")
    parser.add_argument("--device", default="cpu", help="torch device of both models (default cpu)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = args.out or args.demo / REPORT
    try:
        report = run(args.demo, args.panel, out, args.work, args.device)
    except InputError as exc:
        print(f"real_frames: error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(real_section(report)))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
