"""The demo reuses a saved report only when it was made from the same inputs: a baseline's on the
same manifest (its sha256), a report fed detections on the same detections file."""
import json

from eval_fixtures import random_sample, write_manifest

from amodal.evaluation import BASELINES, Detections, DetectionsFile, evaluate, write_detections
from amodal.evaluation.detections import ground_truth
from amodal.evaluation.reuse import cached, made_from


def first_only(found: Detections) -> Detections:
    return Detections(found.masks[:1], found.categories[:1], found.scores[:1], found.instance_ids[:1])


def test_a_baseline_report_made_on_another_manifest_is_recomputed(tmp_path):
    first = write_manifest(tmp_path / "a", {"train": [random_sample(i) for i in range(3)]})
    second = write_manifest(tmp_path / "b", {"train": [random_sample(i) for i in range(10, 14)]})
    path, hull = tmp_path / "convex-hull.json", BASELINES["convex-hull"]
    calls = []

    def compute(manifest):
        def run(predictor):
            calls.append(manifest)
            return evaluate(manifest, predictor)
        return run

    made = cached(path, hull, made_from(first), compute(first))
    assert cached(path, hull, made_from(first), compute(first)) == made and calls == [first]
    remade = cached(path, hull, made_from(second), compute(second))
    assert calls == [first, second] and remade["settings"]["images"] == 4
    assert json.loads(path.read_text())["settings"]["manifest_sha256"] == made_from(second)["manifest_sha256"]


def test_a_report_fed_detections_is_recomputed_when_the_detections_change(tmp_path):
    samples = [random_sample(i) for i in range(3)]
    manifest = write_manifest(tmp_path / "data", {"train": samples})
    found = tmp_path / "found.npz"
    write_detections(found, {s.key: ground_truth(s) for s in samples})
    path, visible, calls = tmp_path / "detected-visible.json", BASELINES["visible"], []

    def compute(predictor):
        calls.append(1)
        return evaluate(manifest, predictor, visible=DetectionsFile(found))

    cached(path, visible, made_from(manifest, found), compute)
    cached(path, visible, made_from(manifest, found), compute)
    assert len(calls) == 1
    write_detections(found, {s.key: first_only(ground_truth(s)) for s in samples})
    cached(path, visible, made_from(manifest, found), compute)
    assert len(calls) == 2
