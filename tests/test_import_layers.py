"""What imports what: evaluation runs without torch (made unimportable), PyBullet or Blender, and the
command line and the numpy-only grasp modules start without torch, PyBullet or Blender."""
import subprocess
import sys
import textwrap

import pytest

from eval_fixtures import hand_sample, write_manifest


def test_evaluation_imports_and_runs_without_torch(tmp_path):
    manifest = write_manifest(tmp_path, {"test": [hand_sample()]})
    script = textwrap.dedent(f"""
        import sys
        sys.modules["torch"] = None          # any 'import torch' now raises ImportError
        import evaluation
        report = evaluation.evaluate({str(manifest)!r}, evaluation.BASELINES["convex-hull"])
        heavy = sorted(set(["pybullet", "bpy", "torchvision"]) & set(sys.modules))
        assert not heavy, "evaluation imported " + ", ".join(heavy)
        print(report["instance"]["miou_full"])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.strip().splitlines()[-1]) == pytest.approx(70.0)


def test_the_command_line_starts_without_torch_pybullet_or_bpy():
    script = ("import sys; import amodal.cli; amodal.cli.build_parser(); import grasp.points, grasp.regions; "
              "print(sorted({'torch', 'pybullet', 'bpy'} & set(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
