"""The generator holds no memory per scene: a worker can make any number of foam scenes.

PyBullet keeps every list a mesh is passed in for good, and its parsed-mesh cache is never
emptied; either, let back in, makes a worker grow with every scene until the machine runs out of
memory (fresh lists for the foam's visual meshes: about 25 MB per scene; for the settling pass's
collision mesh: about 1.5 MB). The figures per scene at real sizes are
``python -m benchmarks.soak``'s.
"""
import numpy as np
import pybullet as pb
from datagen_fixtures import cache_dir, connect, library, single_object_scene, tiny_config  # noqa: F401

from amodal.testing.memory import resident_mb
from datagen.builder import build_world
from datagen.meshes import ellipsoid, write_obj
from datagen.pipeline import scene_samples, tasks

WARM_UP = 6
MEASURED = 18
MAX_MB_PER_SCENE = 0.25
MESH_FILES = 16
MAX_MB_PER_MESH_FILE = 0.2


def typical_slope(readings: list[float]) -> float:
    """The median of the slopes between every two readings (Theil-Sen): a leak raises all of them,
    a one-time allocation (a reused buffer growing to a bigger mesh) only the few that span it."""
    n = len(readings)
    return float(np.median([(readings[j] - readings[i]) / (j - i) for i in range(n) for j in range(i + 1, n)]))


def test_foam_scenes_leave_nothing_behind(cache_dir):
    config = tiny_config(cache_dir, scenes=WARM_UP + MEASURED, views=1, width=64, height=48,
                         objects_per_scene=(3, 5), foam_depth=(0.02, 0.05))
    work = tasks(config)
    for task in work[:WARM_UP]:
        list(scene_samples(config, task))
    readings = []
    for task in work[WARM_UP:]:
        list(scene_samples(config, task))
        readings.append(resident_mb())
    per_scene = typical_slope(readings)
    assert per_scene < MAX_MB_PER_SCENE, f"{per_scene:.2f} MB more resident memory per foam scene"


def test_each_new_mesh_file_is_forgotten_with_its_scene(tmp_path, cache_dir):
    for k in range(MESH_FILES):
        write_obj(tmp_path / f"part{k:02d}.obj", [ellipsoid([0.03, 0.02, 0.01 + k * 1e-4], rings=64, segments=128)])
    lib = library(cache_dir, tmp_path)

    def build(k: int) -> None:
        client = connect()
        build_world(single_object_scene(f"user/part{k:02d}.obj", f"part{k:02d}"), client, lib)
        pb.disconnect(client)

    build(0)
    before = resident_mb()
    for k in range(1, MESH_FILES):
        build(k)
    per_file = (resident_mb() - before) / (MESH_FILES - 1)
    assert per_file < MAX_MB_PER_MESH_FILE, f"{per_file:.2f} MB more resident memory per mesh file loaded"
