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
        import amodal.evaluation
        report = amodal.evaluation.evaluate({str(manifest)!r}, amodal.evaluation.BASELINES["convex-hull"])
        heavy = sorted(set(["pybullet", "bpy", "torchvision"]) & set(sys.modules))
        assert not heavy, "evaluation imported " + ", ".join(heavy)
        print(report["instance"]["miou_full"])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.strip().splitlines()[-1]) == pytest.approx(70.0)


def test_the_command_line_starts_without_torch_pybullet_or_bpy():
    script = ("import sys; import amodal.cli; amodal.cli.build_parser(); "
              "import amodal.grasp.points, amodal.grasp.regions; "
              "print(sorted({'torch', 'pybullet', 'bpy'} & set(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize("blocked, argv, extra", [
    ("torch", ["train", "{manifest}", "--out", "{tmp}/run"], "train"),
    ("pybullet", ["grasp", "replay", "{manifest}", "--masks", "visible"], "sim"),
    ("matplotlib", ["demo", "--out", "{tmp}/demo", "--quick"], "demo"),
])
def test_a_missing_extra_is_named_in_one_line(tmp_path, blocked, argv, extra):
    manifest = write_manifest(tmp_path, {"test": [hand_sample()]})
    argv = [a.format(manifest=manifest, tmp=tmp_path) for a in argv]
    script = (f"import sys; sys.modules[{blocked!r}] = None; from amodal.cli import main; "
              f"sys.exit(main({argv!r}))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    command = " ".join(["amodal"] + argv[:2 if argv[0] == "grasp" else 1])
    assert (done.returncode, done.stderr.strip().splitlines()[-1:]) == (2, [
        f"amodal: error: {command} needs {blocked}, which is not installed: pip install "
        f"'amodal-grasp[{extra}]' (or 'amodal-grasp[all]')"]), done.stderr


@pytest.mark.parametrize("package", ["manifests", "converters", "datagen", "lacnet", "amodal.evaluation",
                                     "amodal.grasp", "amodal.segment", "amodal.browse"])
def test_each_package_names_its_api_and_every_name_resolves(package):
    import importlib
    import importlib.util
    module = importlib.import_module(package)
    assert module.__all__ and module.__doc__
    for name in module.__all__:
        assert getattr(module, name) is not None
        assert importlib.util.find_spec(f"{package}.{name}") is None, \
            f"{package}.{name} is also a submodule, which replaces the name once imported"
