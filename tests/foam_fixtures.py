"""A buried carton for the foam-physics tests, made with the real generator parts (no mocks).

``buried_box_sample``: the 15 x 5 x 5 cm carton of :mod:`grasp_fixtures` on a table under a
foam mound (``Foam.cover``: the share of its footprint buried, 1 = all of it; the mound lies
``depth`` metres above the top where it is deepest, :func:`datagen.foam_surface.burying_profile`),
seen from 0.6 m above and rendered with the foam, with the provenance ``amodal generate``
records (so the replay rebuilds the scene and regenerates the foam).
"""
from __future__ import annotations

from pathlib import Path

from grasp_fixtures import box_sample

import manifests
from datagen.scene import Foam

WHITE = [0.95, 0.95, 0.92, 1.0]


def buried_box_sample(root: Path, depth: float, cover: float = 1.0, seed: int = 0) -> manifests.Sample:
    """The carton at (0.05, 0.04) m, turned 0.5 rad, under a mound ``depth`` m over its highest
    buried top burying ``cover`` of it (meshes under ``root``)."""
    foam = Foam(depth=depth, seed=seed, region=[-0.15, -0.16, 0.25, 0.24], floor=0.0, walls=False, color=WHITE,
                cover=cover)
    return box_sample(root, key=f"buried{depth:g}", foam=foam)
