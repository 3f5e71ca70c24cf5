"""The converters' registry, :data:`CONVERTERS`: one :class:`Converter` per source format, by
name. ``amodal convert NAME`` builds its formats from it and :func:`converters.convert` runs any
of them; a plug-in adds its own with ``CONVERTERS.register(entry.name, entry)``.

A :class:`Converter` says how a format is asked for and what is made of it:

- ``add_options(parser)`` adds to an argparse parser the source positional ``src`` and the
  format's own options (their dests are what ``plan`` reads);
- ``plan(root, options) -> converters.job.Plan``: for the source folder ``root`` (an absolute
  path, checked to be a folder) and the parsed options, the job's name, the convert function, its
  config, the tasks and the producer fields recorded in the manifest;
- ``shard_size``: images per output shard unless the caller gives another.

Built in: ``uoais-sim``, ``osd-amodal``, ``bop`` and ``rgbd-folder`` (docs/SOURCES.md).
"""
from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from converters import bop, osd_amodal, rgbd_folder, uoais_sim
from converters.job import SHARD_SIZE, Plan
from manifests.errors import ConfigError
from manifests.registry import Registry


@dataclass(frozen=True)
class Converter:
    """One source format: its name and ``--help`` texts, its options and its plan (module docstring)."""

    name: str
    help: str
    description: str
    add_options: Callable[[argparse.ArgumentParser], None]
    plan: Callable[[str, argparse.Namespace], Plan]
    shard_size: int = SHARD_SIZE

    def _declared(self) -> list[argparse.Action]:
        parser = argparse.ArgumentParser(prog=self.name, add_help=False)
        self.add_options(parser)
        return [action for action in parser._actions if action.option_strings]

    def option_defaults(self) -> dict[str, Any]:
        """``{dest: default}`` of the options ``add_options`` declares (the source positional left out)."""
        return {action.dest: action.default for action in self._declared()}

    def options(self, given: Mapping[str, Any] | None = None) -> argparse.Namespace:
        """The parsed options of a call from Python: ``given`` (by dest) and the defaults of the rest;
        ConfigError for a name that is no option of this format, or a required option left out."""
        given = dict(given or {})
        declared = self._declared()
        dests = [action.dest for action in declared]
        for dest, value in given.items():
            if dest not in dests:
                raise ConfigError(dest, value, f"no option of converter {self.name} (its options: "
                                               f"{', '.join(dests) or 'none'})")
        for action in declared:
            if action.required and action.dest not in given:
                raise ConfigError(action.dest, None, f"converter {self.name} needs it ({action.option_strings[0]})")
        return argparse.Namespace(**{**self.option_defaults(), **given})


CONVERTERS: Registry[Converter] = Registry("converter")

for _entry in (
    Converter("uoais-sim", help="UOAIS-Sim (COCO JSON + colour/depth PNGs)",
              description="Convert UOAIS-Sim: splits become manifest splits, the scene type (bin/tabletop) goes "
                          "into each sample's meta, the source's boxes and occluded rates are kept and checked "
                          "against the masks (disagreements counted in the manifest stats). Also reads the trees "
                          "written by 'amodal export uoais-coco'.",
              add_options=uoais_sim.add_options, plan=uoais_sim.plan),
    Converter("osd-amodal", help="OSD-0.2-depth with the UOAIS amodal annotations",
              description="Convert OSD-amodal: learn* -> split train, test* -> split test; an instance is occluded "
                          "when its occlusion file exists; depth mm -> metres, 0 stays invalid.",
              add_options=osd_amodal.add_options, plan=osd_amodal.plan),
    Converter("bop", help="a BOP-layout dataset (bop_toolkit, BlenderProc write_bop)",
              description="Convert one split of a BOP-layout dataset: mask = amodal, mask_visib = visible, "
                          "cam_K = K, depth by depth_scale; object ids and poses go into each sample's meta.",
              add_options=bop.add_options, plan=bop.plan),
    Converter("rgbd-folder", help="real RGB-D frames with visible labels (<key>_rgb/depth/label.png)",
              description="Convert a folder of real frames: <key>_rgb.png, <key>_depth.png (uint16), "
                          "<key>_label.png (0 = background, v = object v) and a JSON of per-frame K and "
                          "depth_scale (docs/REAL_FRAMES.md). Split test. The amodal masks are unknown: they are "
                          "written equal to the visible masks, with meta amodal = 'unknown'; 'amodal occlude' "
                          "makes known hidden parts.",
              add_options=rgbd_folder.add_options, plan=rgbd_folder.plan),
):
    CONVERTERS.register(_entry.name, _entry)
