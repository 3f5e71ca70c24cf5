"""Drawing a random scene description from a scene seed (before physics and foam placement).

Each aspect draws from its own child of the scene's ``SeedSequence`` (support, objects, foam,
views), so changing how one aspect is sampled never changes the others. Objects get a random
class, asset, scale (per axis for parametric meshes, uniform for pybullet_data models, both then
multiplied by a size factor drawn in ``object_size`` from a stream of their own; user models
get their file's unit in metres (``--objects-scale``, drawing nothing), or under ``fit`` a uniform
scale drawn so that their largest extent lies in ``FIT_EXTENT``), colour (parametric meshes and
blobs: a hue, or for the share ``neutral_objects`` of them white, grey or black, chosen from a stream
of their own, :func:`_tone`; its basic colour name is recorded with it, :mod:`datagen.object_colours`),
orientation and a spot over the drop area; :func:`datagen.physics.drop` stacks and drops them.
Their looks, a procedural print texture multiplied by the colour and a material, are drawn from the
looks stream (:func:`_looks`).
"""
from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np

from datagen.assets import ALL, FIT_EXTENT, MIXED, SEEN, UNSEEN, Library
from datagen.cameras import ViewRange, sample_camera
from datagen.colour_names import colour_name
from datagen.colour_temperature import draw_kelvin, kelvin_to_rgb
from datagen.object_textures import own_colours, random_object_texture
from datagen.room import Clearance, draw_room
from datagen.scene import FOAM_PLACEMENT, REFERENCE_IRRADIANCE, Foam, Light, Scene, SceneObject, Setup
from datagen.textures import random_texture

TABLE_DROP_HALF = 0.15
TABLE_FOAM_HALF = 0.22
TABLE_MOUND_HALF = 0.32  # room for a mound over a tall object's end to fall off before the region's edge
BIN_MARGIN = 0.03
MIN_FOAM_DEPTH = 0.001
BUILT_IN = ("parametric", "pybullet_data")  # asset sources whose size the generator draws (SceneRanges.object_size)
METALLIC_SHARE = 0.15  # of objects with a material (SceneRanges.materials)
# Children of a scene's SeedSequence: support, objects, foam, views (the first four, as before rooms),
# room, object looks (textures, materials), object tones (neutral or not), object sizes. A child's
# numbers do not depend on how many are spawned, so a stream added last leaves the others' draws as they were.
STREAMS = 8
# A near-neutral object colour (_tone): saturation and value ranges (white card, grey plastic, black
# rubber; real tabletop objects are often these, the floor and walls of the room are too).
NEUTRAL_SATURATION, NEUTRAL_VALUE = (0.0, 0.12), (0.1, 0.97)
# A view's main light (_light): a window (low, daylight) or a ceiling lamp (high, warm to neutral);
# elevations in degrees above the table, colour temperatures in kelvin; sun + sky irradiance per
# REFERENCE_IRRADIANCE and the sun's share of it.
WINDOW_SHARE = 0.35
WINDOW_ELEVATION, LAMP_ELEVATION = (10.0, 40.0), (40.0, 90.0)
WINDOW_KELVIN, LAMP_KELVIN = (4500.0, 6500.0), (2700.0, 5000.0)
LIGHT_TOTAL, SUN_SHARE = (0.7, 1.5), (0.2, 0.7)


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
    room: bool = True  # a finite table in a room (datagen.room); False: the 3 x 3 m plane alone
    object_textures: float = 0.6  # share of parametric objects (recoloured, with UVs) given a print texture
    packaging: float = 0.5  # share of those prints that are packaging in its own colours (datagen.object_textures)
    materials: bool = True  # per-object roughness / specular / metallic variation
    elevation: tuple[float, float] = (25.0, 90.0)  # view elevation above the table, degrees
    distance: tuple[float, float] = (0.45, 1.3)  # camera distance from the look-at point, metres
    camera: str = "d435"  # intrinsics: d435, kinect or "fx,fy,cx,cy" (datagen.cameras)
    objects_scale: str = "auto"  # user meshes' unit: auto, m, mm or fit (datagen.assets.OBJECT_SCALES)
    neutral_objects: float = 0.35  # share of recoloured objects given a near-neutral colour (_tone)
    object_size: tuple[float, float] = (1.0, 1.0)  # factor on the built-in objects' drawn dimensions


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


def _objects(rng: np.random.Generator, ranges: SceneRanges, library: Library, setup: Setup,
             looks: np.random.Generator, tones: np.random.Generator,
             sizes: np.random.Generator) -> list[SceneObject]:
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
        elif ranges.objects_scale == "fit":
            scale = [float(rng.uniform(*FIT_EXTENT)) / library.largest_extent(asset)] * 3
        else:
            scale = [library.unit_scale(asset, ranges.objects_scale)] * 3
        size = float(sizes.uniform(*ranges.object_size))  # drawn for every object: one never shifts another's
        if asset.source in BUILT_IN:
            scale = [s * size for s in scale]
        q = rng.normal(size=4)
        color = _color(rng) if asset.recolor else None
        neutral = _tone(tones, ranges.neutral_objects)
        if color is not None and neutral is not None:
            color = neutral
        texture, material = _looks(looks, ranges, asset.source == "parametric")
        if own_colours(texture):
            color = None  # a print in its own colours: named from its albedo (datagen.object_colours)
        out.append(SceneObject(mesh_id=asset.mesh_id, category=category, scale=[float(s) for s in scale],
                               color=color, color_name=None if color is None else colour_name(color),
                               instance_pool=None if pool == ALL else library.pool_of(category, asset.mesh_id),
                               position=[float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), setup.floor],
                               orientation=list(q / np.linalg.norm(q)), mass=float(rng.uniform(0.1, 0.4)),
                               texture=texture, material=material))
    return out


def _tone(rng: np.random.Generator, share: float) -> list[float] | None:
    """A near-neutral RGBA colour for the share ``share`` of objects, else None; draws the same
    numbers whatever it picks, so one object's tone never shifts another's."""
    u, h, s, v = rng.random(4)
    if u >= share:
        return None
    lo_s, hi_s = NEUTRAL_SATURATION
    lo_v, hi_v = NEUTRAL_VALUE
    return list(colorsys.hsv_to_rgb(h, lo_s + s * (hi_s - lo_s), lo_v + v * (hi_v - lo_v))) + [1.0]


def _looks(rng: np.random.Generator, ranges: SceneRanges, textured: bool) -> tuple[str | None, dict | None]:
    """An object's procedural texture (:mod:`datagen.object_textures`; for the share
    ``ranges.object_textures`` of the ``textured`` ones: parametric meshes, recoloured and with UVs)
    and, with ``ranges.materials``, its material (``METALLIC_SHARE`` of objects metallic). Draws the
    same numbers whatever it picks, so one object's looks never shift another's."""
    dressed, texture = rng.random() < ranges.object_textures, random_object_texture(rng, ranges.packaging)
    metal = rng.random() < METALLIC_SHARE
    roughness, metallic, specular = rng.uniform(0.15, 0.85), rng.uniform(0.7, 1.0), rng.uniform(0.2, 0.8)
    material = {"roughness": float(roughness * (0.5 if metal else 1.0)), "specular": float(specular),
                "metallic": float(metallic) if metal else 0.0}
    return texture if dressed and textured else None, material if ranges.materials else None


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
    """The main light of a room: with ``WINDOW_SHARE`` daylight through a window (low, cool),
    else a ceiling lamp (high, warm to neutral); its colour from a colour temperature, its
    strength and the sky's (ambient) share of it over ``LIGHT_TOTAL`` and ``SUN_SHARE``; its disc
    small (sharp shadows) with ``sharp_probability``, else broad (soft shadows)."""
    window = rng.random() < WINDOW_SHARE
    elevation, kelvin = (WINDOW_ELEVATION, WINDOW_KELVIN) if window else (LAMP_ELEVATION, LAMP_KELVIN)
    el, az = np.radians(rng.uniform(*elevation)), rng.uniform(0, 2 * np.pi)
    direction = [float(np.cos(el) * np.cos(az)), float(np.cos(el) * np.sin(az)), float(np.sin(el))]
    temperature = draw_kelvin(rng, kelvin)
    total, share = REFERENCE_IRRADIANCE * float(rng.uniform(*LIGHT_TOTAL)), float(rng.uniform(*SUN_SHARE))
    angle = float(rng.uniform(0.5, 8.0) if rng.random() < sharp_probability else rng.uniform(15.0, 45.0))
    return Light(direction=direction, color=kelvin_to_rgb(temperature), irradiance=total * share,
                 sky_irradiance=total * (1 - share), angle=angle, temperature=temperature)


def compose(seed: int, ranges: SceneRanges, library: Library) -> Scene:
    """A random scene (objects not yet dropped, foam not yet placed) from ``seed``."""
    r_setup, r_objects, r_foam, r_views, r_room, r_looks, r_tones, r_sizes = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(STREAMS))
    setup = _setup(r_setup, ranges.setup)
    if ranges.room:
        setup.room = draw_room(r_room, setup, Clearance(TABLE_MOUND_HALF, ranges.elevation, ranges.distance))
    views = ViewRange(elevation=ranges.elevation, distance=ranges.distance, camera=ranges.camera)
    cameras = [sample_camera(r_views, drop_area(setup), setup.floor, ranges.width, ranges.height, views)
               for _ in range(ranges.views)]
    lights = [_light(r_views, ranges.sharp_probability) for _ in range(ranges.views)]
    return Scene(setup=setup, objects=_objects(r_objects, ranges, library, setup, r_looks, r_tones, r_sizes),
                 foam=_foam(r_foam, ranges, setup), cameras=cameras, lights=lights)
