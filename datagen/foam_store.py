"""A folder of regenerated foam, so that a scene rebuilt again skips placing and settling it.

Rebuilding a generated sample's world (:func:`datagen.pipeline.rebuild_world`) regenerates its
foam exactly, which is most of the time a grasp trial takes; every instance of a scene, every
view and every replay of it regenerates the same spheres. A :class:`FoamStore` keeps them, one
file per scene:

- ``<folder>/<sha256 of the scene's recorded description>.npz``: ``spheres`` (N, 4) float64
  ``x, y, z, r`` in metres; ``filler_vertices`` (V, 3) float64 and ``filler_faces`` (F, 3) int64,
  absent when the foam has no filler

An entry is used only when its spheres' checksum is the one the scene recorded, so a stale or
foreign entry is regenerated and replaced, never used; entries are written atomically, so
processes may share a folder.
"""
from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from datagen.scene import Foam
from manifests import atomic


def entry_name(scene: dict) -> str:
    """The file name of the entry of the recorded scene description ``scene``: one per scene,
    whichever of its views it is read from."""
    return hashlib.sha256(json.dumps(scene, sort_keys=True).encode()).hexdigest() + ".npz"


class FoamStore:
    """The regenerated foam of rebuilt scenes in ``folder`` (created when first written)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    def path(self, scene: dict) -> Path:
        """The entry of the recorded scene description ``scene`` (``meta["scene"]``)."""
        return self.folder / entry_name(scene)

    def fill(self, scene: dict, foam: Foam) -> bool:
        """Set ``foam.spheres`` and ``foam.filler`` from the entry of ``scene`` if it holds the
        spheres ``scene`` recorded; whether it did."""
        try:
            with np.load(self.path(scene)) as entry:
                spheres = entry["spheres"]
                filler = (entry["filler_vertices"], entry["filler_faces"]) if "filler_faces" in entry else None
        except (FileNotFoundError, KeyError, ValueError, OSError, zipfile.BadZipFile):
            return False
        if replace(foam, spheres=spheres).sphere_digest() != scene["foam"]["sphere_sha256"]:
            return False
        foam.spheres, foam.filler = spheres, filler
        return True

    def keep(self, scene: dict, foam: Foam) -> None:
        """Write the regenerated ``foam`` as the entry of ``scene``."""
        arrays = {"spheres": np.asarray(foam.spheres, dtype=np.float64)}
        if foam.filler is not None:
            arrays |= {"filler_vertices": np.asarray(foam.filler[0], dtype=np.float64),
                       "filler_faces": np.asarray(foam.filler[1], dtype=np.int64)}
        with atomic.atomic_path(self.path(scene)) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
