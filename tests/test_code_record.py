"""Every result records the code it ran on (``amodal.code_record``): the commit and state of a git
checkout, a digest of the packages' sources; the demo's job record, the evaluation and grasp
reports carry it, and a demo folder begun on other code is refused."""
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from eval_fixtures import hand_sample, write_manifest
from grasp_fixtures import box_sample, plain_sample
from grasp_fixtures import write_manifest as write_grasp_manifest
from lacnet_fixtures import one_thread  # noqa: F401
from real_fixtures import toy_frames, write_demo, write_panel

from amodal.cli import main
from amodal.code_record import PACKAGE_DATA, code_record, git_state, package_root, source_digest, source_files
from amodal.demo.job import JOB_NAME, claim, job_record, recipe_hash
from amodal.demo.plan import QUICK, QUICK_CHAIN
from amodal.demo.report_tables import run_table
from benchmarks.real_frames import main as real_frames_main
from manifests.errors import InputError

TREE = {"amodal/__init__.py": '"""tiny"""\n', "amodal/core.py": "X = 1\n", "amodal/browse/__init__.py": "",
        "amodal/browse/static/site.css": "body {}\n", "manifests/__init__.py": "",
        "manifests/manifest.schema.json": "{}\n"}
needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def package_tree(root: Path) -> Path:
    """A tiny tree of two of the packages (modules and package data) under ``root``."""
    for relative, text in TREE.items():
        (root / relative).parent.mkdir(parents=True, exist_ok=True)
        (root / relative).write_text(text)
    return root


def git(root: Path, *args: str) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}
    subprocess.run(["git", "-C", str(root), "-c", "user.name=tests", "-c", "user.email=tests@example.com",
                    "-c", "commit.gpgsign=false", *args], check=True, capture_output=True, env=env)


@needs_git
def test_a_checkout_records_its_commit_and_whether_it_has_changes(tmp_path):
    root = package_tree(tmp_path / "repo")
    (root / ".gitignore").write_text("out/\n")
    git(root, "init", "-q")
    assert git_state(root) == (None, None), "no commit yet"
    git(root, "add", ".")
    git(root, "commit", "-q", "-m", "tiny")
    commit, dirty = git_state(root)
    assert re.fullmatch(r"[0-9a-f]{40}", commit) and dirty is False
    (root / "out").mkdir()
    (root / "out" / "result.json").write_text("{}")
    assert git_state(root) == (commit, False), "an ignored file is no change"
    (root / "notes.txt").write_text("untracked")
    assert git_state(root) == (commit, True), "an untracked file not ignored is a change"
    (root / "notes.txt").unlink()
    (root / "amodal" / "core.py").write_text("X = 2\n")
    record = code_record(root)
    assert record["commit"] == commit and record["dirty"] is True
    assert git_state(root / "amodal") == (None, None), "a folder below the checkout's top is not its root"


def test_no_checkout_or_no_git_records_none(tmp_path, monkeypatch):
    root = package_tree(tmp_path / "installed")
    record = code_record(root)
    assert record["commit"] is None and record["dirty"] is None
    with monkeypatch.context() as without_git:
        without_git.setenv("PATH", str(tmp_path / "no-programs"))
        assert git_state(package_root()) == (None, None)
    assert record == {"commit": None, "dirty": None, "source_digest": source_digest(root),
                      "torch": record["torch"], "numpy": np.__version__, "python": platform.python_version()}
    assert re.fullmatch(r"sha256:[0-9a-f]{64}", record["source_digest"])


def test_the_digest_follows_the_sources_and_nothing_else(tmp_path):
    root = package_tree(tmp_path / "tree")
    assert source_files(root) == sorted(TREE)
    before = source_digest(root)
    (root / "amodal/__pycache__").mkdir()
    (root / "amodal/__pycache__/core.cpython-311.pyc").write_bytes(b"\x00compiled")
    (root / "amodal/notes.txt").write_text("not shipped")
    (root / "amodal/scratch").mkdir()
    (root / "amodal/scratch/tool.py").write_text("# a folder that is no package is not shipped\n")
    assert source_digest(root) == before
    wheel = tmp_path / "site-packages"
    for relative in source_files(root):
        (wheel / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / relative, wheel / relative)
    assert source_digest(wheel) == before, "the same sources laid out as a wheel installs them"
    (root / "amodal/core.py").write_text("X = 3\n")
    changed = source_digest(root)
    assert changed != before
    (root / "amodal/browse/static/site.css").write_text("body { margin: 0 }\n")
    assert source_digest(root) != changed, "package data counts"


def test_the_package_data_is_what_the_wheel_ships_and_the_record_is_cheap():
    pyproject = tomllib.loads((package_root() / "pyproject.toml").read_text())
    shipped = pyproject["tool"]["setuptools"]["package-data"]
    assert {name: list(patterns) for name, patterns in PACKAGE_DATA.items()} == shipped
    files = source_files(package_root())
    assert {"amodal/code_record.py", "manifests/manifest.schema.json", "amodal/browse/static/site.css"} <= set(files)
    assert not any("__pycache__" in f for f in files)
    done = subprocess.run([sys.executable, "-c",
                           "import sys, time; from amodal.code_record import code_record; t = time.perf_counter(); "
                           "code_record(); print(time.perf_counter() - t, 'torch' in sys.modules)"],
                          capture_output=True, text=True, check=True)
    seconds, torch_imported = done.stdout.split()
    assert float(seconds) < 1.0 and torch_imported == "False"


def test_an_eval_report_records_this_checkouts_code(tmp_path, capsys):
    manifest = write_manifest(tmp_path / "data", {"test": [hand_sample()]})
    out = tmp_path / "report.json"
    assert main(["eval", str(manifest), "--method", "visible", "--out", str(out)]) == 0
    code = json.loads(out.read_text())["settings"]["code"]
    assert code.keys() == {"commit", "dirty", "source_digest", "torch", "numpy", "python"}
    assert code["source_digest"] == source_digest(package_root())
    assert code["numpy"] == np.__version__ and code["python"] == platform.python_version()


def test_the_grasp_reports_record_the_code(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AMODAL_CACHE", str(tmp_path / "cache"))
    digest = source_digest(package_root())
    boxes = write_grasp_manifest(tmp_path / "boxes", [box_sample(tmp_path, key="box0")],
                                 objects_dir=tmp_path / "objects")
    replayed = tmp_path / "replay.json"
    assert main(["grasp", "replay", str(boxes), "--masks", "gt-amodal", "--out", str(replayed)]) == 0
    assert json.loads(replayed.read_text())["settings"]["code"]["source_digest"] == digest
    points = tmp_path / "points.json"
    plain = write_grasp_manifest(tmp_path / "real", [plain_sample()])
    assert main(["grasp", "points", str(plain), "--masks", "visible", "--out", str(points)]) == 0
    assert json.loads(points.read_text())["settings"]["code"]["source_digest"] == digest


def test_the_real_frames_benchmark_report_records_the_code(tmp_path, capsys):
    demo, panel = write_demo(tmp_path / "demo"), write_panel(tmp_path / "panel", toy_frames(1))
    out = tmp_path / "real-frames.json"
    assert real_frames_main([str(demo), str(panel), "--out", str(out), "--work", str(tmp_path / "work")]) == 0
    assert json.loads(out.read_text())["settings"]["code"]["source_digest"] == source_digest(package_root())


def job() -> dict:
    return job_record(seed=0, quick=True, plan=QUICK, chain_plan=QUICK_CHAIN, version="1.0")


def test_the_demo_job_records_the_code_and_refuses_a_folder_begun_on_other_code(tmp_path):
    record = job()
    assert record["code"]["source_digest"] == source_digest(package_root())
    other = json.loads(json.dumps(record))
    other["code"]["source_digest"] = "sha256:" + "0" * 64
    assert recipe_hash(other) == recipe_hash(record), "the code is not part of the recipe"
    out = tmp_path / "demo"
    out.mkdir()
    claim(out, other)
    with pytest.raises(InputError) as err:
        claim(out, record)
    message = str(err.value)
    assert f"code.source_digest: 'sha256:{'0' * 64}' -> '{record['code']['source_digest']}'" in message
    assert "begun on other code, and a demo is never resumed on changed code: run it again whole" in message
    old = {k: v for k, v in record.items() if k != "code"}
    (out / JOB_NAME).write_text(json.dumps(old))
    with pytest.raises(InputError, match="code: None -> .*begun before demos recorded their code, and a demo is "
                                         "never resumed on changed code: run it again whole"):
        claim(out, record)
    (out / JOB_NAME).write_text(json.dumps(record))
    claim(out, job())


def test_the_settings_table_shows_the_recorded_code_or_that_none_was():
    code = {"commit": "ab" * 20, "dirty": True, "source_digest": "sha256:" + "c" * 64, "torch": "2.14.1",
            "numpy": "2.4.6", "python": "3.11.7"}
    table = run_table(0, "0123456789ab", code, {"torch": "2.14.1"}, {"[1/6]": 1.0})
    assert f"| code commit | {'ab' * 20} + uncommitted changes |" in table
    assert f"| source digest | {'c' * 12} |" in table and "| numpy | 2.4.6 |" in table
    clean = run_table(0, "0123456789ab", code | {"commit": None, "dirty": None}, {}, {})
    assert "| code commit | not a git checkout |" in clean
    old = run_table(0, "0123456789ab", None, {}, {})
    assert "| code | code not recorded |" in old and "source digest" not in old
