"""Drawing a random scene description from a scene seed (before physics and foam placement).

Each aspect draws from its own child of the scene's ``SeedSequence`` (support, objects, foam,
views), so changing how one aspect is sampled never changes the others. Objects get a random
class, asset, scale (per axis for parametric meshes, uniform for pybullet_data models, none for
user models, which keep their real size), colour (parametric meshes and blobs; its basic colour
name is recorded with it, :mod:`datagen.object_colours`), orientation and a spot over the drop
area; :func:`datagen.physics.drop` stacks and drops them.
"""
from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np

from datagen.assets import ALL, MIXED, SEEN, UNSEEN, Library
from datagen.cameras import ViewRange, sample_camera
from datagen.colour_names import colour_name
from datagen.scene import FOAM_PLACEMENT, REFERENCE_IRRADIANCE, Foam, Light, Scene, SceneObject, Setup
from datagen.textures import random_texture

TABLE_DROP_HALF = 0.15
TABLE_FOAM_HALF = 0.22
TABLE_MOUND_HALF = 0.32  # room for a mound over a tall object's end to fall off before the region's edge
BIN_MARGIN = 0.03
MIN_FOAM_DEPTH = 0.001


@dataclass
class SceneRanges:
    """What a scene may be: set-up, object count, classes, foam depth (m) and buried share
    (None = heaped foam), image size, views, how its foam is placed (``Foam.placement``) and
    which object instances it draws from (``all``, ``seen``, ``unseen`` or ``mixed``)."""

    setup: str = "mixed"
    objects: tuple[int, int] = (3, 15)
    classes: tuple[str, ...] = ()
    foam_depth: tuple[float, float] = (0.0, 0.06)
    foam_cover: tuple[float, float] | None = None
    width: int = 640
    height: int = 480
    views: int = 5
    sharp_probability: float = 0.3
    foam_placement: int = FOAM_PLACEMENT
    instances: str = ALL  # object-instance pool (datagen.assets.POOLS)


def _color(rng: np.random.Generator) -> list[float]:
    return list(colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.3, 1.0), rng.uniform(0.35, 1.0))) + [1.0]


def _setup(rng: np.random.Generator, kind: str) -> Setup:
    if kind == "mixed":
        kind = "tabletop" if rng.random() < 0.5 else "bin"
    tint = list(1 - rng.uniform(0, 0.2, 3)) + [1.0]
    if kind == "tabletop":
        return Setup(kind="tabletop", texture=random_texture(rng), plane_color=tint)
    size = [rng.uniform(0.42, 0.56), rng.uniform(0.30, 0.40), rng.uniform(0.08, 0.14), 0.01]
    return Setup(kind="bin", texture=random_texture(rng), plane_color=tint, bin_size=size, bin_color=_color(rng))


def drop_area(setup: Setup) -> list[float]:
    """``[x0, y0, x1, y1]`` over which objects are released."""
    if setup.kind == "bin":
        hx, hy = setup.bin_size[0] / 2 - BIN_MARGIN, setup.bin_size[1] / 2 - BIN_MARGIN
        return [-hx, -hy, hx, hy]
    h = TABLE_DROP_HALF
    return [-h, -h, h, h]


def _objects(rng: np.random.Generator, ranges: SceneRanges, library: Library, setup: Setup) -> list[SceneObject]:
    x0, y0, x1, y1 = drop_area(setup)
    out = []
    for _ in range(int(rng.integers(ranges.objects[0], ranges.objects[1] + 1))):
        category = ranges.classes[int(rng.integers(len(ranges.classes)))]
        pool = (SEEN, UNSEEN)[int(rng.integers(2))] if ranges.instances == MIXED else ranges.instances
        asset = library.sample(category, rng, pool)
        if asset.source == "parametric":
            scale = list(rng.uniform(0.85, 1.15) * rng.uniform(0.9, 1.1, 3))
        elif asset.source == "pybullet_data":
            scale = [float(rng.uniform(0.8, 1.2))] * 3
        else:
            scale = [1.0] * 3
        q = rng.normal(size=4)
        color = _color(rng) if asset.recolor else None
        out.append(SceneObject(mesh_id=asset.mesh_id, category=category, scale=[float(s) for s in scale],
                               color=color, color_name=None if color is None else colour_name(color),
                               instance_pool=None if pool == ALL else library.pool_of(category, asset.mesh_id),
                               position=[float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), setup.floor],
                               orientation=list(q / np.linalg.norm(q)), mass=float(rng.uniform(0.1, 0.4))))
    return out


def _foam(rng: np.random.Generator, ranges: SceneRanges, setup: Setup) -> Foam | None:
    depth = float(rng.uniform(*ranges.foam_depth))
    seed = int(rng.integers(2 ** 31))
    if depth < MIN_FOAM_DEPTH:
        return None
    if setup.kind == "bin":
        hx, hy = setup.bin_size[0] / 2, setup.bin_size[1] / 2
        region = [-hx, -hy, hx, hy]
    else:
        h = TABLE_FOAM_HALF if ranges.foam_cover is None else TABLE_MOUND_HALF
        region = [-h, -h, h, h]
    white = rng.uniform(0.88, 1.0)
    color = [float(white * t) for t in 1 - rng.uniform(0, 0.06, 3)] + [1.0]
    cover = None if ranges.foam_cover is None else float(rng.uniform(*ranges.foam_cover))
    return Foam(depth=depth, seed=seed, region=region, floor=setup.floor, walls=setup.kind == "bin", color=color,
                cover=cover, placement=ranges.foam_placement)


def _light(rng: np.random.Generator, sharp_probability: float) -> Light:
    """A sun 35-90 degrees high and a bright sky; the sun's disc small (sharp shadows) with
    ``sharp_probability``, else broad (soft shadows)."""
    el, az = np.radians(rng.uniform(35, 90)), rng.uniform(0, 2 * np.pi)
    direction = [float(np.cos(el) * np.cos(az)), float(np.cos(el) * np.sin(az)), float(np.sin(el))]
    color = [float(c) for c in 1 - rng.uniform(0, 0.15, 3)]
    sky, sun = (REFERENCE_IRRADIANCE * float(rng.uniform(lo, hi)) for lo, hi in ((0.45, 0.7), (0.3, 0.55)))
    angle = float(rng.uniform(0.5, 8.0) if rng.random() < sharp_probability else rng.uniform(15.0, 45.0))
    return Light(direction=direction, color=color, irradiance=sun, sky_irradiance=sky, angle=angle)


def compose(seed: int, ranges: SceneRanges, library: Library) -> Scene:
    """A random scene (objects not yet dropped, foam not yet placed) from ``seed``."""
    r_setup, r_objects, r_foam, r_views = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))
    setup = _setup(r_setup, ranges.setup)
    x0, y0, x1, y1 = drop_area(setup)
    target = [(x0 + x1) / 2, (y0 + y1) / 2, setup.floor]
    views = ViewRange()
    cameras = [sample_camera(r_views, target, ranges.width, ranges.height, views) for _ in range(ranges.views)]
    lights = [_light(r_views, ranges.sharp_probability) for _ in range(ranges.views)]
    return Scene(setup=setup, objects=_objects(r_objects, ranges, library, setup), foam=_foam(r_foam, ranges, setup),
                 cameras=cameras, lights=lights)
