"""The generator's settings: everything ``amodal generate`` takes, with its defaults.

A module of its own, light to import (no PyBullet, no renderer), so that the command line reads
its defaults and help from here, and the demo's job record can hold them, without loading the
generator itself (:mod:`datagen.pipeline`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from datagen.assets import ALL, OBJECT_SCALES, POOLS, Library
from datagen.render.registry import DEFAULT_RENDERER, RENDERERS
from manifests.errors import ConfigError

if TYPE_CHECKING:
    from datagen.compose import SceneRanges

SHARD_SCENES = 8  # 40 images per shard at 5 views: fine-grained resume, enough shards for the workers
DEPTH_NOISE = ("none", "realsense", "d435")
OBJECT_SIZE_LIMITS = (0.25, 4.0)  # the factor on the built-in objects' dimensions (object_size)


@dataclass
class GenerateConfig:
    """Everything ``amodal generate`` takes (see its ``--help``); ``foam_depth`` in metres,
    ``foam_cover`` the buried share range of the paper's set-up (None = heaped foam),
    ``foam_settle`` whether the foam's top layer is settled by physics (foam placement 2, else 1),
    ``renderer`` an entry of :data:`datagen.render.registry.RENDERERS` (``samples`` and ``denoise``
    are Blender's)."""

    scenes: int = 10
    views: int = 5
    setup: str = "mixed"
    objects_per_scene: tuple[int, int] = (3, 15)
    foam_depth: tuple[float, float] = (0.0, 0.06)
    foam_cover: tuple[float, float] | None = None
    foam_settle: bool = True
    classes: list[str] = field(default_factory=list)
    instances: str = ALL  # object-instance pool: all, seen, unseen or mixed (datagen.assets)
    seed: int = 0
    width: int = 640
    height: int = 480
    objects_dir: str | None = None
    cache_dir: str | None = None
    depth_noise: str = "none"
    min_visible_px: int = 50
    val_fraction: float = 0.1
    shard_scenes: int = SHARD_SCENES
    renderer: str = DEFAULT_RENDERER
    samples: int = 16
    denoise: bool = False
    room: bool = True
    object_textures: float = 0.6
    packaging: float = 0.5
    materials: bool = True
    elevation: tuple[float, float] = (25.0, 90.0)
    distance: tuple[float, float] = (0.45, 1.3)
    camera: str = "d435"
    objects_scale: str = "auto"  # user meshes' unit (datagen.assets.OBJECT_SCALES)
    rgb_effects: bool = True
    neutral_objects: float = 0.35
    object_size: tuple[float, float] = (1.0, 1.0)  # factor on the built-in objects' dimensions, drawn per object

    def validate(self) -> None:
        """Raise InputError for values no scene can be made with, or the renderer cannot render with."""
        from datagen.cameras import check_views
        from datagen.compose import MIN_FOAM_DEPTH
        lo, hi = self.objects_per_scene
        checks = [(self.scenes >= 1, "scenes", "need >= 1"),
                  (self.views >= 1, "views", "need >= 1"),
                  (self.setup in ("tabletop", "bin", "mixed"), "setup", "use tabletop, bin or mixed"),
                  (1 <= lo <= hi <= 40, "objects_per_scene", "need 1 <= MIN <= MAX <= 40"),
                  (0 <= self.foam_depth[0] <= self.foam_depth[1] <= 0.2, "foam_depth",
                   "need 0 <= MIN <= MAX <= 0.2 m"),
                  (16 <= self.width <= 4096, "width", "need 16..4096"),
                  (16 <= self.height <= 4096, "height", "need 16..4096"),
                  (self.depth_noise in DEPTH_NOISE, "depth_noise", "use none, realsense or d435"),
                  (self.min_visible_px >= 1, "min_visible_px", "need >= 1"),
                  (0 <= self.val_fraction <= 1, "val_fraction", "need 0..1"),
                  (0 <= self.object_textures <= 1, "object_textures", "need a share 0..1"),
                  (0 <= self.packaging <= 1, "packaging", "need a share 0..1"),
                  (0 <= self.neutral_objects <= 1, "neutral_objects", "need a share 0..1"),
                  (OBJECT_SIZE_LIMITS[0] <= self.object_size[0] <= self.object_size[1] <= OBJECT_SIZE_LIMITS[1],
                   "object_size", f"need {OBJECT_SIZE_LIMITS[0]:g} <= LO <= HI <= {OBJECT_SIZE_LIMITS[1]:g}"),
                  (self.shard_scenes >= 1, "shard_scenes", "need >= 1"),
                  (self.renderer in RENDERERS, "renderer", f"use one of {', '.join(RENDERERS)}"),
                  (self.instances in POOLS, "instances", f"use one of {', '.join(POOLS)}"),
                  (self.objects_scale in OBJECT_SCALES, "objects_scale", f"use one of {', '.join(OBJECT_SCALES)}")]
        if self.foam_cover is not None:
            lo, hi = self.foam_cover
            checks += [(0 < lo <= hi <= 1, "foam_cover", "need 0 < MIN <= MAX <= 1"),
                       (self.foam_depth[0] >= MIN_FOAM_DEPTH, "foam_depth",
                        f"foam_cover needs a foam depth MIN >= {MIN_FOAM_DEPTH:g} m (the foam over the buried part)")]
        for ok, name, need in checks:
            if not ok:
                raise ConfigError(name, getattr(self, name), need)
        check_views(tuple(self.elevation), tuple(self.distance), self.camera, self.width, self.height)
        RENDERERS[self.renderer].check(self)

    def library(self) -> Library:
        """The object library this config draws from."""
        return Library(self.cache_dir, self.objects_dir)

    def ranges(self, library: Library) -> SceneRanges:
        """The scene ranges with the class list resolved against ``library``."""
        from datagen.compose import SceneRanges
        from datagen.settle import SETTLED
        return SceneRanges(setup=self.setup, objects=tuple(self.objects_per_scene),
                           classes=tuple(library.expand(self.classes)), foam_depth=tuple(self.foam_depth),
                           foam_cover=None if self.foam_cover is None else tuple(self.foam_cover),
                           width=self.width, height=self.height, views=self.views,
                           foam_placement=SETTLED if self.foam_settle else 1, instances=self.instances,
                           room=self.room, object_textures=self.object_textures, packaging=self.packaging,
                           materials=self.materials,
                           elevation=tuple(self.elevation), distance=tuple(self.distance), camera=self.camera,
                           objects_scale=self.objects_scale, neutral_objects=self.neutral_objects,
                           object_size=tuple(self.object_size))
