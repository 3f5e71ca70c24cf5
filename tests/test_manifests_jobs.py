"""Sharded jobs: identical for any worker count, resumable after SIGKILL, slices merge to the whole."""
import json
import sys
from pathlib import Path

import pytest
from manifests_fixtures import kill_when_paused, run_job

import manifests
from manifests.merge import merge
from manifests.validate import validate


def tree(out: Path) -> dict:
    """The manifest and every shard's bytes of a finished job."""
    shards = {p.name: p.read_bytes() for p in sorted((out / "shards").glob("*.h5"))}
    return {"manifest": json.loads((out / "manifest.json").read_text()), "shards": shards}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "job"
    run_job(str(out), 10)
    return out


def test_any_worker_count_gives_identical_output(reference, tmp_path):
    run_job(str(tmp_path / "w2"), 10, workers=2)
    assert tree(tmp_path / "w2") == tree(reference)
    assert validate(reference, show_progress=False) == []
    ds = manifests.load(reference, split="val")
    assert ds.keys == ["t0000", "t0004", "t0008"]


def test_resume_after_sigkill_equals_uninterrupted(reference, tmp_path):
    out = tmp_path / "killed"
    kill_when_paused([sys.executable, "-m", "manifests_fixtures", str(out), "10"], 7, cwd=Path(__file__).parent)
    assert not (out / "manifest.json").exists()
    done = sorted(p.name for p in (out / "shards").glob("*.json"))
    assert done == ["shard-00000.json", "shard-00001.json"]
    assert list((out / "shards").glob(".shard-00002.h5.tmp-*")), "shard 2 was being written"
    before = {name: (out / "shards" / name).stat().st_mtime_ns for name in done}
    run_job(str(out), 10)
    assert tree(out) == tree(reference)
    assert all((out / "shards" / n).stat().st_mtime_ns == t for n, t in before.items()), "redid finished shards"
    assert not list((out / "shards").glob(".*tmp*"))


def test_a_different_job_in_the_same_folder_is_refused(reference):
    with pytest.raises(manifests.InputError, match="different job"):
        run_job(str(reference), 11)


def test_slices_merge_into_what_one_machine_writes(reference, tmp_path):
    parts = []
    for i in range(3):
        run_job(str(tmp_path / f"s{i}"), 10, slice_=(i, 3))
        parts.append(tmp_path / f"s{i}")
    assert json.loads((parts[1] / "manifest.json").read_text())["slice"] == [1, 3]
    merge([parts[2], parts[0], parts[1]], tmp_path / "merged")
    assert tree(tmp_path / "merged") == tree(reference)


def test_merge_unrelated_datasets_renumbers_and_refuses_duplicate_keys(reference, tmp_path):
    import numpy as np
    from manifests_fixtures import random_sample
    rng = np.random.default_rng(9)
    with manifests.Writer(tmp_path / "other", name="other", producer={"tool": "x"}) as w:
        w.add(random_sample(rng, key="z1"), split="test")
    merged = merge([reference, tmp_path / "other"], tmp_path / "m")
    m = json.loads(merged.read_text())
    assert [s["path"] for s in m["shards"]][-1] == "shards/shard-00004.h5"
    assert m["splits"]["test"] == ["z1"] and m["stats"]["num_images"] == 11
    assert validate(tmp_path / "m", show_progress=False) == []
    with pytest.raises(manifests.InputError, match="appears in more than one input"):
        merge([reference, reference], tmp_path / "dup")


def test_skip_records_bad_tasks(tmp_path, monkeypatch):
    monkeypatch.setenv("JOB_BAD", "2,7")
    run_job(str(tmp_path / "skip"), 10, on_error="skip")
    m = json.loads((tmp_path / "skip/manifest.json").read_text())
    assert m["skipped"] == [{"source": "2", "reason": "task 2: bad input"},
                            {"source": "7", "reason": "task 7: bad input"}]
    assert m["stats"]["num_images"] == 8
    with pytest.raises(manifests.InputError, match="task 2: bad input"):
        run_job(str(tmp_path / "fail"), 10)
    assert not (tmp_path / "fail/manifest.json").exists()
