"""Finished demo folders made of tiny report JSONs and 8x8 datasets, for the tests of
benchmarks.demo_seeds, benchmarks.unseen_classes and benchmarks.results.

A folder of seed S holds ``demo.json`` (seed, a plan, optionally a code record), the held-out
reports of the visible mask (mIoU full 70, occ 0), the convex hull (68, 20) and LAC-Net (70 +
``lead_full``, 20 + ``lead_occ``), every instance scoring its method's mean; ``SCENES`` held-out
scenes of two views; ``TRIALS`` single-view grasp scenes whose first ``good[source]`` trials are Good;
the raw-frame reports and ``stages.json``; with ``novel``, the novel-shape set's reports and an
8x8 dataset whose scene objects carry the given classes and mesh ids.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from eval_fixtures import make_sample, rect, stack, write_manifest

SCENES, TRIALS = 3, 8
SHAPE = (8, 8)
CODE = {"commit": "0" * 40, "dirty": False, "source_digest": "sha256:" + "a" * 64, "torch": "2.14.1",
        "numpy": "2.1.0", "python": "3.11.9"}
NOVEL_OBJECTS = [("duck", "pybullet_data/duck_vhacd.urdf"), ("blob", "pybullet_data/random_urdfs/001/001.urdf"),
                 ("blob", "pybullet_data/random_urdfs/002/002.urdf")]


def write(path: Path, obj: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def evaluation(full: float, occ: float, keys: list[str]) -> dict:
    """An evaluation report whose every instance (one per image) scores ``full`` / ``occ``."""
    rows = [{"key": key, "instance_id": 1, "iou_full": full, "iou_occ": occ} for key in keys]
    return {"instance": {"miou_full": full, "miou_occ": occ}, "per_instance": rows,
            "scene": {"visible": {"f75": 50.0, "overlap_f": 60.0}}}


def replay(good: int, trials: int = TRIALS) -> dict:
    """A grasp replay whose first ``good`` trials are Good, trial k showing grasp scene k."""
    outcomes = ["Good"] * good + ["Poor"] * (trials - good)
    return {"table": {"total": {"Good": good}}, "trials": [{"key": f"g{k}", "instance_id": 1, "outcome": o}
                                                           for k, o in enumerate(outcomes)]}


def dataset(out: Path, keys: list[str], scene_of, objects: list[tuple[str, str]] | None = None) -> None:
    """An 8x8 dataset of one instance per image, image ``key`` of scene ``scene_of(key)``; with
    ``objects``, image k shows scene object k % len(objects) as the generator's provenance records it."""
    samples = []
    for i, key in enumerate(keys):
        category, mesh = objects[i % len(objects)] if objects else ("box", None)
        mask = stack(rect(SHAPE, (2, 5), (2, 5)), shape=SHAPE)
        sample = make_sample(mask, mask, key=key, categories=[category], seed=i)
        sample.meta = {"scene_index": scene_of(key)}
        if objects:
            placed = [{"category": c, "mesh_id": m} for c, m in objects]
            sample.meta.update(scene={"objects": placed}, instance_objects=[i % len(objects)])
        samples.append(sample)
    write_manifest(out, {"test": samples})


def heldout_keys() -> list[str]:
    return [f"s{k}_v{v}" for k in range(SCENES) for v in range(2)]


def demo_folder(root: Path, seed: int, *, lead_full: float = 2.0, lead_occ: float = 3.0, good: dict | None = None,
                code: dict | None = None, plan_views: int = 2,
                novel: tuple[float, float, list[tuple[str, str]]] | None = None, real_hits: int | None = None) -> Path:
    """A finished demo folder of ``seed`` under ``root`` (module docstring); ``novel``: LAC-Net's
    leads on the novel set and its scene objects; ``real_hits``: the segmenter's hits of a
    real-frames report (of 20 labels, 25 detections). The datasets are written once per ``root``."""
    folder = root / f"demo-{seed}"
    good = good or {"visible": 2, "convex-hull": 3, "lacnet": 5, "gt-amodal": 7}
    write(folder / "demo.json", {"seed": seed, "quick": False, "plan": {"views": plan_views},
                                 **({"code": code} if code else {})})
    keys = heldout_keys()
    for name, (full, occ) in {"visible": (70.0, 0.0), "convex-hull": (68.0, 20.0),
                              "lacnet": (70.0 + lead_full, 20.0 + lead_occ)}.items():
        write(folder / "eval" / f"{name}.json", evaluation(full, occ, keys))
    write(folder / "eval/detected-lacnet.json", evaluation(40.0, 10.0, keys))
    for source, count in good.items():
        write(folder / "grasp" / f"{source}.json", replay(count))
    for source, count in {"chain": 2, "detected-visible": 1, "truth": 6}.items():
        write(folder / "grasp" / f"target-{source}.json", replay(count))
    write(folder / "stages.json", {"[1/6]": 1.0 + seed / 100, "[2/6]": 2.5})
    for name, made in (("heldout", lambda out: dataset(out, keys, lambda key: int(key[1]))),
                       ("grasp", lambda out: dataset(out, [f"g{k}" for k in range(TRIALS)], lambda key: int(key[1:])))):
        shared = root / "datasets" / name
        if not shared.exists():
            made(shared)
        shutil.copytree(shared, folder / "data" / name)
    if real_hits is not None:
        panel = {"hits": real_hits, "labels": 20, "detections": 25, "recall": 100 * real_hits / 20,
                 "precision": 100 * real_hits / 25, "f75": 10.0}
        write(folder / "eval/real-frames.json", {
            "settings": {"frames": 4, "objects": 20, "labels": "How the labels were made: by hand.\nMore.",
                         "panel_sha256": "ab" * 32, "occluded": {"images": 30, "instances": 200}},
            "segmenter": {"panel": panel, "frames": []},
            "amodal": {m: {"miou_full": full, "miou_occ": occ, "instances": 200, "occluded_instances": 60}
                       for m, (full, occ) in {"visible": (90.0, 0.0), "convex-hull": (80.0, 35.0),
                                              "lacnet": (85.0, 30.0)}.items()}})
    if novel:
        full, occ, objects = novel
        for name, (f, o) in {"visible": (80.0, 0.0), "convex-hull": (78.0, 20.0),
                             "lacnet": (80.0 + full, 20.0 + occ)}.items():
            write(folder / "eval" / f"novel-{name}.json", evaluation(f, o, keys))
        dataset(folder / "data/novel", keys, lambda key: int(key[1]), objects)
    return folder
