"""LAC-Net on shapes no training scene has, against the baselines: the held-out scenes of the demo
hold unseen *instances* of its 14 training classes (the ``paper`` group, ``datagen.shapes.CLASSES``:
meshes no training scene has, of classes it has); this set holds objects of none of those classes,
PyBullet's duck and teddy bear (one mesh each) and its random blobs (a thousand meshes), buried as
the demo's held-out scenes are. PyBullet's mug is not among them: mug and cup are training classes.

    python -m benchmarks.unseen_classes demo-0 demo-1 [--scenes 48]

For each finished ``amodal demo`` folder it generates ``DEMO/data/novel`` (``--scenes`` scenes of
the demo's plan, two views each, seed S + 7, classes ``NOVEL_CLASSES``; made once), evaluates the
honest baselines (the visible mask, its convex hull, the hull cut by depth) and the demo's
LAC-Net checkpoint, predicting as the folder's job record says, on it (``DEMO/eval/novel-*.json``,
reused while they record the same inputs; a baseline registered after a folder's set was made is
scored alone) and prints held-out mIoU full / occ per seed and the set's census: per class the
meshes, the objects (each counted once per scene, however many views show it) and the scenes that
hold one. The claims over seeds are decided on the results page (``python -m benchmarks.results``),
with the held-out claims of the same seeds as one family.
"""
from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import manifests
from amodal.commands.options import positive_int
from amodal.demo.job import JOB_NAME, lacnet_predictor
from amodal.demo.plan import DemoPlan
from amodal.demo.stages import generate
from amodal.evaluation import evaluate
from amodal.evaluation.baselines import honest_baselines
from amodal.evaluation.compare import scenes_of
from amodal.evaluation.reuse import cached, made_from
from amodal.predictors import resolve
from benchmarks.demo_seeds import LACNET, METRICS, baselines_of, report, seeded, set_figures, table
from manifests.errors import InputError

NOVEL_CLASSES = ("duck", "teddy", "blob")
NOVEL_SET = "shapes no training scene has"
NOVEL_KINDS = "PyBullet's duck and teddy bear (one mesh each) and its random blobs (a thousand meshes)"
NOVEL_DATA = "data/novel"  # the set's folder in a demo folder
SEED_OFFSET = 7  # the novel set's scenes: a seed of its own beside the demo's S, S + 1, S + 2


def demo_plan(folder: Path) -> DemoPlan:
    """The plan a demo folder's job record holds."""
    plan = report(folder, JOB_NAME)["plan"]
    return DemoPlan(**{k: tuple(v) if isinstance(v, list) else v for k, v in plan.items()})


def make_novel(folder: Path, scenes: int) -> Path:
    """Generate and evaluate the novel-shape set of ``folder`` (module docstring); each part made
    once, reports reused while they record the same inputs."""
    seed = report(folder, JOB_NAME)["seed"]
    novel = generate(folder / NOVEL_DATA, demo_plan(folder), seed=seed + SEED_OFFSET, scenes=scenes,
                     instances="all", classes=NOVEL_CLASSES)
    score_novel(folder)
    return novel


def score_novel(folder: Path) -> None:
    """Evaluate the honest baselines and the demo's LAC-Net on the novel-shape set of ``folder``
    (``DEMO/eval/novel-<method>.json``), each report reused while it records the same inputs."""
    novel = folder / NOVEL_DATA
    predictors = {**{name: resolve(name) for name in honest_baselines()},
                  LACNET: lacnet_predictor(report(folder, JOB_NAME), folder / "run/checkpoint.pt")}
    for name, predictor in predictors.items():
        cached(folder / f"eval/novel-{name}.json", predictor, made_from(novel),
               lambda p, n=name: evaluate(novel, p, name=n))


def census(dataset: Path) -> dict:
    """``{"scenes": n, "classes": {class: {"objects": n, "meshes": [mesh id], "scenes": n}}}`` of a
    generated set: an object is a scene object of the provenance (``meta["instance_objects"]``),
    counted once however many views show it."""
    objects, scenes = {}, set()
    with manifests.opened(dataset) as ds:
        for sample in ds:
            placed = sample.meta["scene"]["objects"]
            scenes.add(sample.scene)
            for category, index in zip(sample.categories, sample.meta["instance_objects"]):
                objects[(sample.scene, index)] = (category, placed[index]["mesh_id"])
    classes = {}
    for (scene, _), (category, mesh) in sorted(objects.items()):
        entry = classes.setdefault(category, {"objects": 0, "meshes": set(), "scenes": set()})
        entry["objects"] += 1
        entry["meshes"].add(mesh)
        entry["scenes"].add(scene)
    return {"scenes": len(scenes), "classes": {c: {"objects": e["objects"], "meshes": sorted(e["meshes"]),
                                                   "scenes": len(e["scenes"])} for c, e in sorted(classes.items())}}


def novel_run(folder: Path) -> dict:
    """The novel-shape reports of ``folder`` (made by :func:`make_novel`) as a run of
    ``benchmarks.demo_seeds`` (``seed``, ``miou``, ``instances``, ``heldout_scenes``; no grasps),
    with the set's :func:`census`; InputError for a set holding a class not of ``NOVEL_CLASSES``."""
    seed = report(folder, JOB_NAME)["seed"]
    novel = folder / NOVEL_DATA
    counts = census(novel)
    other = sorted(set(counts["classes"]) - set(NOVEL_CLASSES))
    if other:
        raise InputError(f"{novel}: holds {', '.join(other)}, not of the set's classes ({', '.join(NOVEL_CLASSES)}); "
                         f"delete it and {folder}/eval/novel-*.json, and make it again with "
                         "python -m benchmarks.unseen_classes")
    methods = [*baselines_of(folder, "eval", "novel-"), LACNET]
    evals = {m: report(folder, "eval", f"novel-{m}.json") for m in methods}
    return {"seed": seed, "good": {}, "census": counts,
            "miou": {m: {k: evals[m]["instance"][k] for k in METRICS} for m in methods},
            "instances": {m: [{**r, "key": (seed, r["key"])} for r in evals[m]["per_instance"]] for m in methods},
            "heldout_scenes": seeded(seed, scenes_of(novel))}


def pooled_census(runs: list[dict]) -> dict:
    """The :func:`census` of several seeds' sets together: objects and scenes summed, meshes counted
    once (``{"scenes": n, "objects": n, "classes": {class: {"objects", "meshes", "scenes"}}}``, counts)."""
    classes = {}
    for c in NOVEL_CLASSES:
        entries = [r["census"]["classes"][c] for r in runs if c in r["census"]["classes"]]
        classes[c] = {"objects": sum(e["objects"] for e in entries), "scenes": sum(e["scenes"] for e in entries),
                      "meshes": len({m for e in entries for m in e["meshes"]})}
    return {"scenes": sum(r["census"]["scenes"] for r in runs),
            "objects": sum(e["objects"] for e in classes.values()), "classes": classes}


def by_class(counts: dict) -> list[tuple[str, dict]]:
    """The census's ``(class, counts)`` in ``NOVEL_CLASSES`` order (a record read back has its keys sorted)."""
    classes = counts["classes"]
    order = [c for c in NOVEL_CLASSES if c in classes] + sorted(set(classes) - set(NOVEL_CLASSES))
    return [(c, classes[c]) for c in order]


def census_line(counts: dict) -> str:
    """The pooled census in words: per class its meshes, objects and scenes, and the set's scenes."""
    return "; ".join(f"{c}: {counted(e['meshes'], 'mesh', 'meshes')}, {counted(e['objects'], 'object')} in "
                     f"{counted(e['scenes'], 'scene')}" for c, e in by_class(counts)) + (
        f" ({counted(counts['scenes'], 'scene')} in all)")


def counted(n: int, one: str, many: str | None = None) -> str:
    """``n`` and the word for one or many of them ("1 mesh", "3 meshes")."""
    return f"{n} {one if n == 1 else many or one + 's'}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished `amodal demo --out` folders, one per seed")
    parser.add_argument("--scenes", type=positive_int, default=48,
                        help="novel-shape scenes per demo folder (default 48, as many as the held-out set)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        for folder in args.runs:
            make_novel(folder, args.scenes)
        runs = [novel_run(folder) for folder in args.runs]
    except InputError as exc:
        print(f"unseen_classes: error: {exc}", file=sys.stderr)
        return 2
    print(f"The {NOVEL_SET}: {census_line(pooled_census(runs))}; held-out mIoU full / occ")
    print()
    print(table(set_figures(runs)))
    print()
    print("The claims over seeds: python -m benchmarks.results (with the held-out claims of the same seeds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
