"""Converters as shared jobs: identical output for 1 and 2 workers, resume after a real SIGKILL."""
import subprocess
import sys
from pathlib import Path

import pytest
from convert_fixtures import digest, run_cli, write_osd, write_uoais_sim
from manifests_fixtures import kill_when_paused

from manifests.validate import validate

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    root = tmp_path_factory.mktemp("jobs") / "UOAIS-Sim"
    write_uoais_sim(root, {"train": 30, "val": 6}, size=(160, 120), instances=6)
    return root


@pytest.fixture(scope="module")
def reference(source):
    out = source.parent / "reference"
    assert run_cli("convert", "uoais-sim", source, "--out", out, "--shard-size", "2") == 0
    return out


def test_two_workers_write_what_one_writes(tmp_path):
    write_osd(tmp_path / "osd", names=tuple(f"learn{i}" for i in range(5)) + ("test1", "test62"))
    for workers in (1, 2):
        assert run_cli("convert", "osd-amodal", tmp_path / "osd", "--out", tmp_path / f"w{workers}",
                       "--workers", workers, "--shard-size", "2") == 0
    assert len(digest(tmp_path / "w1")["shards"]) == 4
    assert digest(tmp_path / "w2") == digest(tmp_path / "w1")


def test_resume_after_sigkill_equals_an_uninterrupted_run(source, reference, tmp_path):
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "amodal", "convert", "uoais-sim", str(source), "--out", str(out),
               "--shard-size", "2"]
    kill_when_paused(command, 5, cwd=ROOT)
    assert not (out / "manifest.json").exists()
    done = sorted(p.name for p in (out / "shards").glob("shard-*.json"))
    assert done == ["shard-00000.json", "shard-00001.json"]
    assert list((out / "shards").glob(".shard-00002.h5.tmp-*")), "shard 2 was being written"
    before = {name: (out / "shards" / name).stat().st_mtime_ns for name in done}
    rerun = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert digest(out) == digest(reference)
    assert all((out / "shards" / n).stat().st_mtime_ns == t for n, t in before.items()), "redid finished shards"
    assert not list((out / "shards").glob(".*tmp*"))
    assert validate(out, show_progress=False) == []


def test_another_job_in_the_same_folder_is_refused(source, reference, capsys):
    assert run_cli("convert", "uoais-sim", source, "--out", reference, "--shard-size", "3") == 2
    assert "different job" in capsys.readouterr().err


def test_slices_merge_into_the_whole(source, reference, tmp_path):
    for i in range(2):
        assert run_cli("convert", "uoais-sim", source, "--out", tmp_path / f"s{i}", "--shard-size", "2",
                       "--shard", f"{i}/2") == 0
    assert run_cli("manifest", "merge", tmp_path / "s1", tmp_path / "s0", "--out", tmp_path / "merged") == 0
    assert digest(tmp_path / "merged") == digest(reference)
