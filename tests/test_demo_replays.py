"""The demo's grasp replay jobs: the foam of their scenes regenerated once, before jobs that start
together, and taken from the store by every trial after."""
import dataclasses
import json

from foam_fixtures import buried_box_sample
from grasp_fixtures import write_manifest

from amodal.demo.replays import GraspJob, fill_foam, job_config, run_grasp_job
from amodal.grasp.runner import replayed_images


def without_seconds(report: dict) -> list[dict]:
    return [{k: v for k, v in trial.items() if k != "seconds"} for trial in report["trials"]]


def test_jobs_started_together_find_each_scene_s_foam_filled_once(tmp_path, monkeypatch):
    monkeypatch.setenv("AMODAL_CACHE", str(tmp_path / "cache"))
    first, other = buried_box_sample(tmp_path, depth=0.03), buried_box_sample(tmp_path, depth=0.02, seed=1)
    second_view = dataclasses.replace(first, key="buried0.03-view1")
    manifest = write_manifest(tmp_path / "buried", [first, second_view, other], objects_dir=tmp_path / "objects")
    store, jobs = tmp_path / "foam", [GraspJob("gt-amodal"), GraspJob("visible")]
    assert replayed_images(manifest, job_config(jobs[0], str(store))) == [0, 2], "one image per scene"
    fill_foam(manifest, jobs, str(store))
    entries = {path: path.stat().st_mtime_ns for path in store.glob("*.npz")}
    assert len(entries) == 2, "two scenes, two entries"
    filled = run_grasp_job(str(manifest), jobs[0], str(store))
    assert {path: path.stat().st_mtime_ns for path in store.glob("*.npz")} == entries, \
        "no trial regenerated a scene's foam"
    fresh = run_grasp_job(str(manifest), jobs[0], str(tmp_path / "fresh"))
    assert without_seconds(filled) == without_seconds(fresh) and len(filled["trials"]) == 3
    assert json.dumps(filled["table"]) == json.dumps(fresh["table"])
