"""Grasp replays of a demo stage: one job per masks source, run in processes of their own, each
report reused while it records the same predictor and inputs (``amodal.evaluation.reuse``), the
jobs sharing one folder of regenerated foam (:mod:`datagen.foam_store`)."""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from amodal.demo.stages import stage_workers
from amodal.evaluation.detections import VISIBLE_GT
from amodal.evaluation.reuse import current, made_from
from amodal.runtime import same_set_up
from manifests import atomic

if TYPE_CHECKING:
    from amodal.evaluation import Predictor
    from amodal.grasp import ReplayConfig


@dataclass(frozen=True)
class GraspJob:
    """One grasp replay of a stage: the masks source ``masks`` (a name or checkpoint that
    ``amodal.predictors.resolve`` knows, with the grasp commands' ``GRASP_FLIP_AVERAGE``) fed the
    visible source ``visible`` (a ``--visible`` spec; reported as ``visible_name``), with the
    replay settings ``config`` (None: defaults); a checkpoint's masks cut by depth with
    ``depth_cut``."""

    masks: str
    config: ReplayConfig | None = None
    visible: str = VISIBLE_GT
    visible_name: str | None = None
    depth_cut: bool = False

    def predictor(self) -> Predictor:
        """The predictor of ``masks`` as the grasp commands resolve it."""
        from amodal.predictors import GRASP_FLIP_AVERAGE, resolve
        return resolve(self.masks, flip_average=GRASP_FLIP_AVERAGE, depth_cut=self.depth_cut)

    def inputs(self, manifest: Path) -> dict:
        """What the job's report records of its inputs on ``manifest`` (:func:`made_from`)."""
        return made_from(manifest, None if self.visible == VISIBLE_GT else self.visible)


def job_config(job: GraspJob, foam_store: str) -> ReplayConfig:
    """The replay settings of ``job``, its scenes' foam kept in the folder ``foam_store``."""
    from amodal.grasp import ReplayConfig
    return replace(job.config or ReplayConfig(), foam_store=foam_store)


def run_grasp_job(manifest: str, job: GraspJob, foam_store: str) -> dict:
    """The grasp replay report of ``job`` on ``manifest``'s scenes, their foam kept in the
    folder ``foam_store``."""
    from amodal.grasp import replay
    from amodal.visible_sources import opened_visible
    config = job_config(job, foam_store)
    with opened_visible(job.visible) as visible:
        return replay(manifest, job.predictor(), config, name=job.masks, visible=visible,
                      visible_name=job.visible_name)


def fill_foam(manifest: Path, jobs: list[GraspJob], foam_store: str) -> None:
    """The foam of every scene that ``jobs`` replay on ``manifest`` regenerated into ``foam_store``,
    :func:`stage_workers` processes sharing the scenes, so that jobs started together do not each
    regenerate all of them (:func:`amodal.grasp.runner.fill_foam_store`)."""
    from amodal.grasp.runner import fill_foam_store, replayed_images
    from manifests.worker_pool import run_unordered
    workers, calls, taken = stage_workers(), [], set()
    distinct = {repr(c): c for c in (job_config(job, foam_store) for job in jobs)}  # a config is not hashable
    for config in distinct.values():
        images = [i for i in replayed_images(manifest, config) if i not in taken]
        taken.update(images)
        calls += [(str(manifest), config, images[w::workers]) for w in range(workers) if images[w::workers]]
    for _ in run_unordered(fill_foam_store, calls, workers=workers, calls_per_worker=max(len(calls), 1),
                           initializer=same_set_up()):
        pass


def replay_jobs(out: Path, manifest: Path, jobs: dict[str, GraspJob]) -> dict[str, dict]:
    """``{name: replay report}`` of each job on ``manifest``, the missing ones run
    :func:`stage_workers` at a time in processes of their own, each written to ``out/<name>.json``
    as it finishes, the scenes' foam kept in ``out/foam`` (filled first when more than one job
    is missing: :func:`fill_foam`)."""
    from manifests.worker_pool import run_unordered
    paths = {name: out / f"{name}.json" for name in jobs}
    reports = {name: current(paths[name], job.predictor(), job.inputs(manifest)) for name, job in jobs.items()}
    missing = [name for name, report in reports.items() if report is None]
    if len(missing) > 1:
        fill_foam(manifest, [jobs[name] for name in missing], str(out / "foam"))
    calls = [(str(manifest), jobs[name], str(out / "foam")) for name in missing]
    for i, report in run_unordered(run_grasp_job, calls, workers=stage_workers(), calls_per_worker=1,
                                   initializer=same_set_up()):
        atomic.write_json(paths[missing[i]], report)
        reports[missing[i]] = report
    return reports
