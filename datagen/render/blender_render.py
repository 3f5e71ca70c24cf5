"""Blender's Cycles path tracer (``bpy`` 4.2, CPU) behind :class:`datagen.render.base.Renderer`.

The Blender scene is built from the same description and the same PyBullet world as the default
renderer (:mod:`datagen.render.blender_scene`): every visual shape of every object body, at its
PyBullet link pose (read again before each view), so both renderers see the same geometry.

Each view is rendered twice. The beauty pass (``samples`` paths per pixel, 1.5 px
Blackman-Harris filter, optional OpenImageDenoise) gives ``Frame.rgb`` (H, W, 3) uint8 through
Blender's AgX view transform (Punchy look). The geometry pass (one path per pixel through the pixel centre, no
bounces) gives ``Frame.depth`` (H, W) float32 from Cycles' Z pass, which for a perspective camera
is already planar depth along the optical axis in metres (0 where the ray hits nothing before
``far``), and ``Frame.labels`` (H, W) int32 from the object-index pass (object k has pass index
k + 1; support, foam and sky 0), never from depth tests. Both passes come back through small
files in a private temporary folder (an 8-bit BMP and an uncompressed float32 OpenEXR): without
a window, ``bpy`` hands out render pixels only through files.

Amodal silhouettes stay PyBullet's (:class:`~datagen.render.pybullet_render.PyBulletRenderer`),
united with the object's Blender visible mask of the same view, so that amodal contains visible
also where the two rasterisers round a boundary pixel differently.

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
import pybullet as pb

from datagen.assets import Library
from datagen.builder import World
from datagen.render.base import Frame, Window
from datagen.render.blender_camera import blender_camera
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.scene import Camera, Light, Scene
from datagen.textures import texture_path
from manifests.errors import InputError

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
        raise InputError(f"--renderer blender needs Blender's Python module bpy 4.2; install it with "
                         f"{INSTALL_HINT} (bpy==4.2.0, Python 3.11)") from err
    import _cycles
    if denoise and not getattr(_cycles, "with_openimagedenoise", False):
        raise InputError("--denoise: this bpy build has no OpenImageDenoise; render without --denoise")
    return bpy


def scene_seed(scene: Scene) -> int:
    """A seed fixed by the scene's content (support, objects, foam), for its materials and lights."""
    d = scene.to_dict()
    key = json.dumps({k: d[k] for k in ("setup", "objects", "foam")}, sort_keys=True)
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "little")


def _camera_key(camera: Camera) -> str:
    """A string that identifies a view (its intrinsics, size, pose and clipping)."""
    return json.dumps(asdict(camera), sort_keys=True)


def _pose(position, orientation) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = np.reshape(pb.getMatrixFromQuaternion(orientation), (3, 3))
    m[:3, 3] = position
    return m


def link_frame(client: int, body: int, link: int) -> np.ndarray:
    """4x4 world pose of a link's URDF frame, which PyBullet's visual shapes are relative to (the
    base pose PyBullet reports is the inertial frame)."""
    if link >= 0:
        state = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
        return _pose(state[4], state[5])
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    inertial = pb.getDynamicsInfo(body, -1, physicsClientId=client)
    return _pose(pos, orn) @ np.linalg.inv(_pose(inertial[3], inertial[4]))


class BlenderRenderer:
    """Renders a built :class:`~datagen.builder.World` of ``scene`` with Cycles (see the module
    docstring); ``world`` must have been built from ``scene`` with ``library``."""

    def __init__(self, world: World, scene: Scene, library: Library, config: BlenderConfig | None = None):
        self.config = config or BlenderConfig()
        self._bpy = require_bpy(self.config.denoise)
        from datagen.render import blender_scene as bs
        self._bs = bs
        self.world = world
        self._pybullet = PyBulletRenderer(world)
        self._seed = scene_seed(scene)
        rng = np.random.default_rng(self._seed)
        bs.reset(self.config.threads)
        self._composite, self._beauty, self._geometry = bs.compositor()
        self._parts = self._add_bodies(scene, rng)
        bs.add_plane(scene.setup, texture_path(scene.setup.texture, library.cache_dir), rng)
        if world.foam and scene.foam is not None and scene.foam.spheres is not None and len(scene.foam.spheres):
            bs.add_foam(scene.foam, self.config.instance_foam, rng)
        self._sun = bs.add_lights(rng, [0.0, 0.0, scene.setup.floor])
        self._camera = bs.add_object("camera", self._bpy.data.cameras.new("camera"))
        self._bpy.context.scene.camera = self._camera
        self._tmp = tempfile.TemporaryDirectory(prefix="amodal_blender_")
        self._last: tuple[str, np.ndarray] | None = None

    def _add_bodies(self, scene: Scene, rng: np.random.Generator) -> list[tuple]:
        """Blender objects for the visual shapes of the objects and of the support (the bin's boxes;
        the table plane is built from the scene): (body, link, Blender object, link_from_object)."""
        bs, client, cache = self._bs, self.world.client, {}
        parts = []
        bin_surface = bs.bin_surface(scene.setup, rng)
        bodies = [(k + 1, body, scene.objects[k].color) for k, body in enumerate(self.world.objects)]
        bodies += [(0, body, None) for body in self.world.support]
        for index, body, color in bodies:
            roughness = float(rng.uniform(0.15, 0.85))
            metallic = float(rng.uniform(0.6, 1.0)) if rng.random() < 0.25 else 0.0
            for shape in pb.getVisualShapeData(body, physicsClientId=client):
                _, link, geom, dims, filename, pos, orn, rgba = shape[:8]
                if geom == pb.GEOM_PLANE or (geom == pb.GEOM_MESH and not filename):
                    continue
                if geom == pb.GEOM_MESH:
                    data, image = bs.obj_mesh(Path(filename.decode()), cache)
                    scale = np.asarray(dims, dtype=np.float64)
                elif geom in (pb.GEOM_BOX, pb.GEOM_SPHERE, pb.GEOM_CYLINDER):
                    kind = {pb.GEOM_BOX: "box", pb.GEOM_SPHERE: "sphere", pb.GEOM_CYLINDER: "cylinder"}[geom]
                    data, image, scale = bs.primitive_mesh(kind, dims), None, np.ones(3)
                else:
                    raise InputError(f"body {body}: visual shape type {geom} is not supported by the Blender renderer")
                surface = bin_surface if index == 0 else bs.Surface(color or list(rgba), roughness, metallic, image)
                obj = bs.add_object(f"body{body}_{link}", data, bs.material(f"body{body}_{link}", surface), index)
                parts.append((body, link, obj, _pose(pos, orn) @ np.diag([*scale, 1.0])))
        return parts

    def _sync(self, camera: Camera, light: Light) -> None:
        """Object poses from PyBullet, the camera and this view's sun."""
        for body, link, obj, local in self._parts:
            obj.matrix_world = (link_frame(self.world.client, body, link) @ local).T.tolist()
        settings = blender_camera(camera)
        scene = self._bpy.context.scene
        scene.render.resolution_x, scene.render.resolution_y = camera.width, camera.height
        scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = settings.pixel_aspect_x, settings.pixel_aspect_y
        data = self._camera.data
        data.sensor_fit, data.sensor_width, data.lens = "HORIZONTAL", settings.sensor_width, settings.lens
        data.shift_x, data.shift_y = settings.shift_x, settings.shift_y
        data.clip_start, data.clip_end = settings.clip_start, settings.clip_end
        self._camera.matrix_world = settings.matrix_world.T.tolist()
        self._bs.set_sun(self._sun, light.direction, light.color, light.diffuse)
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
        self._last = (_camera_key(camera), labels)
        return Frame(rgb=np.ascontiguousarray(bgr[..., ::-1]), depth=depth, labels=labels)

    def silhouette(self, camera: Camera, index: int, window: Window) -> np.ndarray:
        """PyBullet's silhouette of object ``index`` in ``window``, united with its Blender visible
        mask when ``camera`` is the last view rendered."""
        mask = self._pybullet.silhouette(camera, index, window)
        if self._last is not None and self._last[0] == _camera_key(camera):
            mask |= self._last[1][window.y0:window.y1, window.x0:window.x1] == index + 1
        return mask

    def bounds(self, index: int) -> np.ndarray:
        """The object's world AABB, from PyBullet."""
        return self._pybullet.bounds(index)
