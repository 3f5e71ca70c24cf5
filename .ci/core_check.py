"""Checks of the core install (no extras), run by .ci/core-install inside a fresh environment:
the five import names, no torch or PyBullet, and a dataset converted, validated and evaluated."""
import importlib.metadata
import importlib.util
import json
import subprocess
import sys
import tempfile
from pathlib import Path

TOP_LEVEL = ["amodal", "converters", "datagen", "lacnet", "manifests"]
AMODAL = [str(Path(sys.executable).with_name("amodal"))]


def amodal(*argv: str, expect: int = 0) -> str:
    done = subprocess.run(AMODAL + list(argv), capture_output=True, text=True)
    if done.returncode != expect:
        sys.exit(f"amodal {' '.join(argv)}: exit {done.returncode}, expected {expect}\n{done.stderr}")
    return done.stdout + done.stderr


def main() -> None:
    top = importlib.metadata.distribution("amodal-grasp").read_text("top_level.txt").split()
    if sorted(top) != TOP_LEVEL:
        sys.exit(f"top-level import names {sorted(top)}, expected {TOP_LEVEL}")
    for heavy in ("torch", "torchvision", "pybullet", "matplotlib"):
        if importlib.util.find_spec(heavy) is not None:
            sys.exit(f"the core install brought {heavy}")
    from amodal.testing.source_trees import write_uoais_sim
    with tempfile.TemporaryDirectory() as tmp:
        root, out = Path(tmp) / "UOAIS-Sim", Path(tmp) / "data"
        write_uoais_sim(root)
        amodal("convert", "uoais-sim", str(root), "--out", str(out))
        amodal("manifest", "validate", str(out))
        amodal("eval", str(out), "--method", "visible", "--out", str(Path(tmp) / "eval.json"))
        report = json.loads((Path(tmp) / "eval.json").read_text())
        if not 0 < report["instance"]["miou_full"] < 100:
            sys.exit(f"visible mIoU {report['instance']['miou_full']} on the converted fixture")
        said = amodal("train", str(out), "--out", str(Path(tmp) / "run"), expect=2)
        if "pip install 'amodal-grasp[train]'" not in said:
            sys.exit(f"amodal train without torch said: {said}")
    print(f"core install: import names {top}, no torch; convert, validate, eval visible "
          f"(mIoU {report['instance']['miou_full']:.1f}); train names its extra")


if __name__ == "__main__":
    main()
