"""Source datasets in and out of the unified format: the converters of public amodal datasets and
real frames, their registry, the exports to other layouts and occlusion pasting.

- converters, one module per source format: ``uoais_sim`` (UOAIS-Sim), ``osd_amodal``
  (OSD-amodal), ``bop`` (BOP layout), ``rgbd_folder`` (real RGB-D frames with visible labels);
  each lists its images as JSON-able *tasks* (``build_tasks``) and turns one task into one
  :class:`manifests.Sample` (``convert_image``). What they share: ``converters.job`` (the task
  and the shared resumable job, :func:`make_job`), ``converters.images`` (strict image reading),
  ``converters.source_files`` (keys, name order, strict JSON);
- the registry :data:`CONVERTERS` (``converters.registry``) of those formats by name, which
  ``amodal convert`` builds its formats from and plug-ins extend, and :func:`convert`, which runs
  one by name;
- exports: ``coco_export`` (standard COCO instance JSON with the amodal masks alongside) and
  ``uoais_export`` (the UOAIS-Sim layout, read back by ``uoais_sim``);
- ``occlusion_paste``: known occlusions made in real frames by pasting objects over others.

    import converters
    converters.convert("uoais-sim", "UOAIS-Sim", "converted", {"split": "train"}, workers=2)
"""
from __future__ import annotations

from converters.conversion import convert
from converters.job import SHARD_SIZE, Convert, Plan, describe, fault_task, make_job, produce
from converters.registry import CONVERTERS, Converter

__all__ = ["CONVERTERS", "SHARD_SIZE", "Convert", "Converter", "Plan", "convert", "describe", "fault_task",
           "make_job", "produce"]
