"""Blender's Cycles path tracer (``bpy`` 4.2, CPU) behind :class:`datagen.render.base.Renderer`.

The Blender scene is built from the settled scene description alone
(:mod:`datagen.render.blender_scene`): each object's visual parts (:mod:`datagen.visuals`: its
OBJ, or the meshes and primitives of its URDF) at its recorded pose, the support and the foam,
so it sees the geometry the PyBullet renderer draws of the world built from the same description.
An object's material is its recorded ``material`` (roughness, metallic, "Specular IOR Level"; one
drawn from the scene's seed for provenance without it), its colour times its image: the procedural
``texture`` through the mesh's UVs, else the texture its OBJ's MTL names (a user mesh's own
colours, untinted), else none.

Each view is rendered twice. The beauty pass (``samples`` paths per pixel, 1.5 px
Blackman-Harris filter, optional OpenImageDenoise) gives ``Frame.rgb`` (H, W, 3) uint8 through
Blender's AgX view transform (Punchy look). The geometry pass (one path per pixel through the pixel centre, no
bounces) gives ``Frame.depth`` (H, W) float32 from Cycles' Z pass, which for a perspective camera
is already planar depth along the optical axis in metres (0 where the ray hits nothing before
``far``), and ``Frame.labels`` (H, W) int32 from the object-index pass (object k has pass index
k + 1; support, foam and sky 0), never from depth tests. Both passes come back through small
files in a private temporary folder (an 8-bit BMP and an uncompressed float32 OpenEXR): without
a window, ``bpy`` hands out render pixels only through files.

Light: the view's :class:`~datagen.scene.Light` sets the sun (direction, colour, irradiance as
Blender's sun strength in W/m^2, and the disc's angle, which softens its shadows) and the sky's
strength (``SKY_STRENGTH`` per ``REFERENCE_IRRADIANCE`` of sky irradiance).

``bpy`` holds one Blender file per process: constructing a renderer empties it, so only the
newest renderer of a process may render.
"""
from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from datagen.assets import Library
from datagen.object_textures import object_texture_path
from datagen.render.base import Frame
from datagen.render.blender_camera import blender_camera
from datagen.scene import Camera, Light, Scene, pose_matrix
from datagen.textures import texture_path
from datagen.visuals import asset_visuals
from manifests.errors import ConfigError, InputError

INSTALL_HINT = 'pip install ".[blender]"'
BEAUTY_FILTER = 1.5
CENTRE_FILTER = 0.01


@dataclass
class BlenderConfig:
    """Cycles settings: paths per pixel, denoising, foam instancing (False: realised copies,
    for the benchmark) and CPU threads (0 = all cores)."""

    samples: int = 16
    denoise: bool = False
    instance_foam: bool = True
    threads: int = 0


def _blender_scripts(path: str) -> bool:
    """Whether ``path`` is one of the script folders Blender puts on sys.path when imported."""
    parts = Path(path).parts
    return "scripts" in parts and ("bpy" in parts or "blender" in parts)


def _import_bpy():
    """``import bpy``, also in a process spawned by one that had already imported it."""
    try:
        import bpy
    except ModuleNotFoundError as err:
        if err.name != "_bpy":
            raise
        # A process spawned by one that had imported bpy inherits Blender's script folders at the
        # front of sys.path, where they hide the bpy extension module: drop them, import again.
        sys.modules.pop("bpy", None)
        sys.path[:] = [p for p in sys.path if not _blender_scripts(p)]
        import bpy
    return bpy


def require_bpy(denoise: bool = False):
    """The ``bpy`` module, or an InputError that says how to install it (or, with ``denoise``,
    that this build lacks OpenImageDenoise; the pip wheel has it)."""
    try:
        bpy = _import_bpy()
    except ImportError as err:
        raise InputError(f"the blender renderer needs Blender's Python module bpy 4.2; install it with "
                         f"{INSTALL_HINT} (bpy==4.2.0, Python 3.11)") from err
    import _cycles
    if denoise and not getattr(_cycles, "with_openimagedenoise", False):
        raise ConfigError("denoise", True, "this bpy build has no OpenImageDenoise; render without denoising")
    return bpy


def scene_seed(scene: Scene) -> int:
    """A seed fixed by the scene's content (support, objects, foam), for its materials and lights."""
    d = scene.to_dict()
    key = json.dumps({k: d[k] for k in ("setup", "objects", "foam")}, sort_keys=True)
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "little")


def _camera_key(camera: Camera) -> str:
    """A string that identifies a view (its intrinsics, size, pose and clipping)."""
    return json.dumps(asdict(camera), sort_keys=True)


class BlenderRenderer:
    """Renders a settled :class:`~datagen.scene.Scene` (its description, see the module
    docstring) with Cycles, its meshes and textures from ``library``."""

    def __init__(self, scene: Scene, library: Library, config: BlenderConfig | None = None):
        self.config = config or BlenderConfig()
        self._bpy = require_bpy(self.config.denoise)
        from datagen.render import blender_scene as bs
        self._bs = bs
        self._seed = scene_seed(scene)
        rng = np.random.default_rng(self._seed)
        bs.reset(self.config.threads)
        self._composite, self._beauty, self._geometry = bs.compositor()
        self._add_objects(scene, library, rng)
        bs.add_bin(scene.setup, rng)
        if scene.setup.room is None:
            bs.add_plane(scene.setup, texture_path(scene.setup.texture, library.cache_dir), rng)
        else:
            bs.add_room(scene.setup.room, library.cache_dir, rng)
        if scene.foam is not None and scene.foam.spheres is not None and len(scene.foam.spheres):
            bs.add_foam(scene.foam, self.config.instance_foam, rng)
        self._sun, self._sky = bs.add_lights(rng, [0.0, 0.0, scene.setup.floor])
        self._camera = bs.add_object("camera", self._bpy.data.cameras.new("camera"))
        self._bpy.context.scene.camera = self._camera
        self._tmp = tempfile.TemporaryDirectory(prefix="amodal_blender_")

    def _add_objects(self, scene: Scene, library: Library, rng: np.random.Generator) -> None:
        """Blender objects for the visual parts of every scene object, at its recorded pose;
        object k gets pass index k + 1."""
        bs, cache = self._bs, {}
        for k, placed in enumerate(scene.objects):
            roughness = float(rng.uniform(0.15, 0.85))
            metallic = float(rng.uniform(0.6, 1.0)) if rng.random() < 0.25 else 0.0
            looks = placed.material or {"roughness": roughness, "metallic": metallic, "specular": 0.5}
            printed = None if placed.texture is None else object_texture_path(placed.texture, library.cache_dir)
            world_from_body = pose_matrix(placed.position, placed.orientation)
            for n, part in enumerate(asset_visuals(library.resolve(placed.mesh_id), placed.scale)):
                if part.kind == "mesh":
                    data, image = bs.obj_mesh(part.path, cache)
                    scale = np.diag([*part.size, 1.0])
                else:
                    data, image, scale = bs.primitive_mesh(part.kind, part.size), None, np.eye(4)
                image = printed or image
                color = placed.color or part.rgba or (bs.WHITE if image is not None else bs.DEFAULT_COLOR)
                surface = bs.Surface(color, looks["roughness"], looks["metallic"], image, specular=looks["specular"])
                name = f"object{k}_{n}"
                obj = bs.add_object(name, data, bs.material(name, surface), k + 1)
                obj.matrix_world = (world_from_body @ part.body_from_part @ scale).T.tolist()

    def _sync(self, camera: Camera, light: Light) -> None:
        """The camera and this view's sun and sky."""
        settings = blender_camera(camera)
        scene = self._bpy.context.scene
        scene.render.resolution_x, scene.render.resolution_y = camera.width, camera.height
        scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = settings.pixel_aspect_x, settings.pixel_aspect_y
        data = self._camera.data
        data.sensor_fit, data.sensor_width, data.lens = "HORIZONTAL", settings.sensor_width, settings.lens
        data.shift_x, data.shift_y = settings.shift_x, settings.shift_y
        data.clip_start, data.clip_end = settings.clip_start, settings.clip_end
        self._camera.matrix_world = settings.matrix_world.T.tolist()
        self._bs.set_light(self._sun, self._sky, light)
        digest = hashlib.sha256(f"{self._seed}/{_camera_key(camera)}".encode()).digest()
        scene.cycles.seed = int.from_bytes(digest[:4], "little") & 0x7FFFFFFF

    def _pass(self, name: str, beauty: bool) -> Path:
        """Render one pass to ``<tmp>/<name>`` and return the path."""
        scene = self._bpy.context.scene
        cycles, image = scene.cycles, scene.render.image_settings
        cycles.samples = self.config.samples if beauty else 1
        cycles.use_denoising = beauty and self.config.denoise
        cycles.filter_width = BEAUTY_FILTER if beauty else CENTRE_FILTER
        cycles.max_bounces = self._bs.MAX_BOUNCES if beauty else 0
        scene.node_tree.links.new(self._beauty if beauty else self._geometry, self._composite.inputs["Image"])
        if beauty:
            image.file_format, image.color_mode, image.color_depth = "BMP", "RGB", "8"
        else:
            image.file_format, image.color_mode, image.color_depth = "OPEN_EXR", "RGB", "32"
            image.exr_codec = "NONE"
        path = Path(self._tmp.name) / name
        scene.render.filepath = str(path)
        with self._bs.quiet():
            self._bpy.ops.render.render(write_still=True)
        return path

    def _read_exr(self, path: Path) -> np.ndarray:
        """(H, W, 4) float32 pixels of a float image file, top row first."""
        img = self._bpy.data.images.load(str(path), check_existing=False)
        try:
            img.colorspace_settings.is_data = True
            w, h = img.size
            buf = np.empty(w * h * 4, dtype=np.float32)
            img.pixels.foreach_get(buf)
        finally:
            self._bpy.data.images.remove(img)
        return buf.reshape(h, w, 4)[::-1]

    def render(self, camera: Camera, light: Light) -> Frame:
        """The whole scene: RGB, planar metric depth (0 = nothing) and object labels."""
        self._sync(camera, light)
        bgr = cv2.imread(str(self._pass("beauty.bmp", beauty=True)), cv2.IMREAD_COLOR)
        geometry = self._read_exr(self._pass("geometry.exr", beauty=False))
        depth = geometry[..., 0].astype(np.float32)
        hit = np.isfinite(depth) & (depth > 0) & (depth < camera.far)
        labels = np.where(hit, np.rint(geometry[..., 1]), 0).astype(np.int32)
        depth = np.where(hit, depth, 0.0).astype(np.float32)
        return Frame(rgb=np.ascontiguousarray(bgr[..., ::-1]), depth=depth, labels=labels)
