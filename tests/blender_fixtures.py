"""Small generated scenes for the Blender renderer tests: drawn by :func:`datagen.compose.compose`,
dropped and buried in foam by :func:`datagen.pipeline.make_world`, like ``amodal generate`` does."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pybullet as pb

from datagen.assets import Library
from datagen.builder import World
from datagen.cameras import look_at
from datagen.compose import SceneRanges, compose
from datagen.pipeline import Timer, make_world
from datagen.scene import Camera, Scene

CLASSES = ("box", "mug", "banana", "bottle", "bowl", "drill", "duck")
BLOCK_BPY = textwrap.dedent("""
    import sys

    class NoBpy:
        def find_spec(self, name, path=None, target=None):
            if name == "bpy" or name.startswith("bpy."):
                raise ModuleNotFoundError(f"No module named {name!r}")
            return None

    sys.meta_path.insert(0, NoBpy())
""")


def make_scene(client: int, cache: Path, *, objects: int = 5, width: int = 160, height: int = 120,
               views: int = 2, seed: int = 4, foam: bool = True) -> tuple[Scene, World, Library]:
    """A dropped bin scene with ``objects`` objects (paper classes and the pybullet_data duck, a
    URDF whose base frame is not its mesh frame) under 4-6 cm of foam, or without foam, seen from
    above and near, so that the objects are large and the table fills every view; on the table of a
    room (:mod:`datagen.room`)."""
    library = Library(cache_dir=cache)
    ranges = SceneRanges(setup="bin", objects=(objects, objects), classes=CLASSES,
                         foam_depth=(0.04, 0.06) if foam else (0.0, 0.0), width=width, height=height, views=views,
                         elevation=(55.0, 90.0), distance=(0.5, 0.8), room=True)
    scene = compose(seed, ranges, library)
    return scene, make_world(scene, client, library, Timer()), library


def skewed(camera: Camera, aspect: float = 1.06, shift=(6.0, -4.0)) -> Camera:
    """``camera`` with non-square pixels (``fy = aspect * fx``) and a moved principal point."""
    K = np.array(camera.K, dtype=np.float64)
    K[1, 1] = aspect * K[0, 0]
    K[0, 2] += shift[0]
    K[1, 2] += shift[1]
    return Camera(K=K.tolist(), width=camera.width, height=camera.height,
                  world_from_camera=camera.world_from_camera, near=camera.near, far=camera.far)


def oblique(camera: Camera, elevation: float = 30.0, distance: float = 0.6, azimuth: float = 0.3) -> Camera:
    """``camera``'s intrinsics on a low view of the origin (``elevation`` degrees, ``distance`` m,
    ``azimuth`` radians), which sees past the table onto the room's floor and walls."""
    e = np.radians(elevation)
    eye = distance * np.array([np.cos(e) * np.cos(azimuth), np.cos(e) * np.sin(azimuth), np.sin(e)])
    return Camera(K=camera.K, width=camera.width, height=camera.height,
                  world_from_camera=look_at(eye, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]).tolist())


def connect() -> int:
    """A fresh headless PyBullet client."""
    return pb.connect(pb.DIRECT)


def run_without_bpy(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh Python whose import system refuses ``bpy`` (a finder on
    ``sys.meta_path``), which is what a machine without the wheel looks like."""
    return subprocess.run([sys.executable, "-c", BLOCK_BPY + textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=120)
