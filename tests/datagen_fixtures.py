"""Small scenes, configs and helpers for the datagen tests (no conftest; import what you need)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from datagen.assets import Library
from datagen.cameras import look_at
from datagen.config import GenerateConfig
from datagen.meshes import box, write_obj
from datagen.scene import Camera, Light, Scene, SceneObject, Setup

BOX_SIZE = (0.10, 0.08, 0.05)
LIGHT = Light(direction=[0.3, 0.2, 1.0], color=[1.0, 1.0, 1.0], irradiance=1.2, sky_irradiance=1.8, angle=30.0)


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory) -> Path:
    """One mesh/texture cache for the whole test session."""
    return tmp_path_factory.mktemp("amodal-cache")


@pytest.fixture(scope="session")
def box_dir(tmp_path_factory) -> Path:
    """A user model folder holding one box of known size ``BOX_SIZE`` (metres), centred."""
    root = tmp_path_factory.mktemp("objects")
    write_obj(root / "known_box.obj", [box(BOX_SIZE)])
    return root


def connect() -> int:
    """A fresh DIRECT PyBullet client."""
    return pb.connect(pb.DIRECT)


def camera(eye, target, width: int = 160, height: int = 120, focal: float = 150.0, up=(0.0, 1.0, 0.0),
           cx: float | None = None, cy: float | None = None) -> Camera:
    """A pinhole camera at ``eye`` looking at ``target``."""
    K = [[focal, 0.0, (width - 1) / 2 if cx is None else cx], [0.0, focal, (height - 1) / 2 if cy is None else cy],
         [0.0, 0.0, 1.0]]
    return Camera(K=K, width=width, height=height, world_from_camera=look_at(eye, target, up).tolist())


def single_object_scene(mesh_id: str, category: str, orientation=(0.0, 0.0, 0.0, 1.0), z: float = 0.1,
                        color=(0.8, 0.3, 0.2, 1.0)) -> Scene:
    """One object above a textured table, no foam."""
    obj = SceneObject(mesh_id=mesh_id, category=category, scale=[1.0, 1.0, 1.0], color=list(color),
                      position=[0.0, 0.0, z], orientation=list(orientation))
    return Scene(setup=Setup(kind="tabletop", texture="wood/01", plane_color=[1.0, 1.0, 1.0, 1.0]), objects=[obj])


def tiny_config(cache_dir: Path, **overrides) -> GenerateConfig:
    """A config that makes small images of few objects quickly."""
    values = dict(scenes=2, views=2, width=96, height=72, objects_per_scene=(3, 5), foam_depth=(0.02, 0.04),
                  cache_dir=str(cache_dir), shard_scenes=1)
    values.update(overrides)
    return GenerateConfig(**values)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two bool masks (1 when both are empty)."""
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else 1.0


def library(cache_dir: Path, objects_dir: Path | None = None) -> Library:
    """The object library over the session cache."""
    return Library(cache_dir, objects_dir)
