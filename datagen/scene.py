"""A backend-free description of one generated scene: what :mod:`datagen.builder` turns into a
PyBullet world and what each image's ``meta["scene"]`` records.

Conventions: world frame z up, metres; quaternions ``[x, y, z, w]``; colours RGBA in 0..1.
A :class:`Camera` uses the OpenCV convention (x right, y down, z forward); ``world_from_camera``
is its 4x4 pose and ``K`` its 3x3 intrinsics for a ``width`` x ``height`` image whose pixel
(u, v) has its centre at integer coordinates. An object's pose is its PyBullet base frame (the
mesh frame for OBJ assets, the inertial frame for URDF ones), as read by
``getBasePositionAndOrientation`` and restored by ``resetBasePositionAndOrientation``.

:meth:`Scene.to_dict` gives JSON-able provenance; the foam spheres themselves are not stored
(they are thousands) but regenerated exactly by :func:`datagen.foam.place_foam` from the foam
parameters, its seed and the object poses; ``sphere_count`` and ``sphere_sha256`` check that.
"""
from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, field, fields

import numpy as np
from scipy.spatial.transform import Rotation

DERIVED = {"spheres", "filler"}
FOAM_PLACEMENT = 2  # how new foam is placed: 1 procedural (datagen.foam), 2 then settled (datagen.settle)
REFERENCE_IRRADIANCE = 3.0  # W/m^2: a renderer's full-strength light; older provenance's coefficient 1
SHARP_SUN, BROAD_SUN = 1.0, 30.0  # degrees: a light source's angular diameter, sharp or soft shadows


def pose_matrix(position, quaternion) -> np.ndarray:
    """4x4 pose from a position (3,) and an ``[x, y, z, w]`` quaternion (the scene's order)."""
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(quaternion).as_matrix()
    m[:3, 3] = position
    return m


@dataclass
class SceneObject:
    """One object: asset id, class, per-axis mesh scale, colour (None = the asset's own), pose,
    and ``color_name``, the basic colour term of what it looks like (:mod:`datagen.object_colours`;
    None in provenance made before it was recorded)."""

    mesh_id: str
    category: str
    scale: list[float]
    color: list[float] | None
    position: list[float]
    orientation: list[float]
    mass: float = 0.2
    color_name: str | None = None
    instance_pool: str | None = None  # "seen" / "unseen" when drawn from a pool, None: from every mesh
    texture: str | None = None  # a procedural object texture (datagen.object_textures); None: plain colour
    material: dict | None = None  # {"roughness", "specular", "metallic"} in 0..1; None: the renderers' defaults


@dataclass
class Backdrop:
    """One unlabelled background box (far furniture or objects): ``centre`` and ``half`` extents
    in metres, turned by ``yaw`` radians about z, in ``color`` with an optional ``texture``."""

    centre: list[float]
    half: list[float]
    yaw: float
    color: list[float]
    texture: str | None = None


@dataclass
class Room:
    """A finite table standing on a floor in a room; its top is the support's surface (z = 0).

    ``table``: ``[length x, width y, top thickness, height]`` in metres, centred on the world
    origin; the floor lies at ``-height``; ``walls``: distances of the four walls from the origin
    ``[-x, +x, -y, +y]`` and ``wall_height`` above the floor; each surface has a procedural
    texture (:mod:`datagen.textures`) and a colour multiplied into it; ``backdrops``: the
    unlabelled far boxes. Visual only: physics keeps its infinite plane at z = 0.
    """

    table: list[float]
    table_texture: str
    table_color: list[float]
    floor_texture: str
    floor_color: list[float]
    walls: list[float]
    wall_height: float
    wall_texture: str
    wall_color: list[float]
    backdrops: list[Backdrop] = field(default_factory=list)

    @classmethod
    def from_dict(cls, d: dict) -> Room:
        """The room of ``asdict`` output."""
        return cls(**{**d, "backdrops": [Backdrop(**b) for b in d.get("backdrops", [])]})


@dataclass
class Setup:
    """The support: ``tabletop`` (a textured plane) or ``bin`` (a tray on the plane).

    ``bin_size`` is ``[inner length x, inner width y, wall height, wall thickness]`` (bin only);
    ``texture`` names a procedural texture of :mod:`datagen.textures`; ``room``: the finite table,
    floor, walls and background around it (None: provenance made before rooms, a 3 x 3 m plane).
    """

    kind: str
    texture: str
    plane_color: list[float]
    bin_size: list[float] | None = None
    bin_color: list[float] | None = None
    room: Room | None = None

    @classmethod
    def from_dict(cls, d: dict) -> Setup:
        """The set-up of ``asdict`` output (with or without a room)."""
        room = d.get("room")
        return cls(**{**d, "room": None if room is None else Room.from_dict(room)})

    @property
    def floor(self) -> float:
        """Height of the surface the objects and foam rest on (the bin floor or the plane)."""
        return self.bin_size[3] if self.kind == "bin" else 0.0

    def bin_boxes(self) -> tuple[list[list[float]], list[list[float]]]:
        """The tray as five boxes, (half extents, centres) in metres: the floor plate, then the
        walls at -x, +x, -y, +y (none for a tabletop)."""
        if self.kind != "bin":
            return [], []
        lx, ly, wall_h, t = self.bin_size
        halves = [[lx / 2 + t, ly / 2 + t, t / 2], [t / 2, ly / 2 + t, wall_h / 2], [t / 2, ly / 2 + t, wall_h / 2],
                  [lx / 2, t / 2, wall_h / 2], [lx / 2, t / 2, wall_h / 2]]
        centres = [[0, 0, t / 2], [-(lx + t) / 2, 0, wall_h / 2], [(lx + t) / 2, 0, wall_h / 2],
                   [0, -(ly + t) / 2, wall_h / 2], [0, (ly + t) / 2, wall_h / 2]]
        return halves, centres


@dataclass
class Foam:
    """Foam poured up to a mean fill ``depth`` (where it lies) over ``region`` ``[x0, y0, x1, y1]``;
    or, with ``cover`` (0..1), a mound burying that share of the objects' footprint from one end,
    lying ``depth`` above the highest buried top (see :mod:`datagen.foam_surface`).

    ``seed`` fixes the heap/drift profile and the sphere jitter; radii are uniform in
    ``[radius_min, radius_max]``; ``walls`` means the region's border holds the foam (a bin)
    instead of the foam sloping down at its angle of repose; ``placement`` says how the spheres
    are placed (``FOAM_PLACEMENT``; provenance without it is placement 1), so that a scene
    rebuilds as it was made. Filled in by :func:`datagen.foam.place_foam` (and, placement 2,
    :func:`datagen.settle.settle_foam`): ``spheres`` (N, 4) float64 ``x, y, z, r`` (the top
    layers, all that can be seen or touched) and the ``filler`` surface just below them that
    stands for the buried bulk, as ``(vertices (M, 3) float64, faces (K, 3) int64)``.
    """

    depth: float
    seed: int
    region: list[float]
    floor: float
    walls: bool
    color: list[float]
    radius_min: float = 0.0025
    radius_max: float = 0.003
    cover: float | None = None
    placement: int = FOAM_PLACEMENT
    spheres: np.ndarray | None = field(default=None, repr=False)
    filler: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    def sphere_digest(self) -> str:
        """sha256 of the sphere array (float64 little-endian), to check a regeneration."""
        arr = np.ascontiguousarray(self.spheres if self.spheres is not None else np.zeros((0, 4)), dtype="<f8")
        return hashlib.sha256(arr.tobytes()).hexdigest()


@dataclass
class Camera:
    """A pinhole camera (OpenCV convention, see the module docstring)."""

    K: list[list[float]]
    width: int
    height: int
    world_from_camera: list[list[float]]
    near: float = 0.05
    far: float = 4.0


@dataclass
class Light:
    """The daylight of one view in physical terms, which each renderer maps onto its own model.

    A distant sun in ``direction`` (a vector pointing towards it), of linear RGB ``color`` (white
    = 1) and ``irradiance`` (W/m^2 on a surface facing it), whose disc spans ``angle`` degrees (a
    small sun casts sharp shadows, a broad one, like a cloud-covered sky, soft ones); and the
    sky's diffuse light, ``sky_irradiance`` (W/m^2 on a surface facing up). Irradiances are on
    the renderers' fixed exposure, where ``REFERENCE_IRRADIANCE`` lights a white surface fully.
    ``temperature``: the colour temperature (K) ``color`` was made from
    (:func:`datagen.colour_temperature.kelvin_to_rgb`); None: a colour drawn directly (older provenance).
    """

    direction: list[float]
    color: list[float]
    irradiance: float
    sky_irradiance: float
    angle: float
    temperature: float | None = None

    @classmethod
    def from_dict(cls, d: dict) -> Light:
        """The light of ``asdict`` output; also of older provenance, which recorded the PyBullet
        renderer's coefficients (``ambient``, ``diffuse``, ``specular``, ``shadow``) instead."""
        if "irradiance" in d:
            return cls(**d)
        return cls(direction=d["direction"], color=d["color"], irradiance=REFERENCE_IRRADIANCE * d["diffuse"],
                   sky_irradiance=REFERENCE_IRRADIANCE * d["ambient"], angle=SHARP_SUN if d["shadow"] else BROAD_SUN)


@dataclass
class Scene:
    """Everything needed to rebuild and render a scene; ``lights[v]`` lights ``cameras[v]``."""

    setup: Setup
    objects: list[SceneObject]
    foam: Foam | None = None
    cameras: list[Camera] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-able provenance (foam spheres summarised by count and digest)."""
        foam = None
        if self.foam is not None:
            foam = {f.name: getattr(self.foam, f.name) for f in fields(Foam) if f.name not in DERIVED}
            foam["sphere_count"] = 0 if self.foam.spheres is None else int(len(self.foam.spheres))
            foam["sphere_sha256"] = self.foam.sphere_digest()
        return {"setup": asdict(self.setup), "objects": [asdict(o) for o in self.objects], "foam": foam,
                "cameras": [asdict(c) for c in self.cameras], "lights": [asdict(lt) for lt in self.lights]}

    @classmethod
    def from_dict(cls, d: dict) -> Scene:
        """The scene of :meth:`to_dict` output (foam spheres still to be placed)."""
        foam = None
        if d.get("foam") is not None:
            names = {f.name for f in fields(Foam)} - DERIVED
            foam = Foam(**{"placement": 1} | {k: v for k, v in d["foam"].items() if k in names})
        return cls(setup=Setup.from_dict(d["setup"]), objects=[SceneObject(**o) for o in d["objects"]], foam=foam,
                   cameras=[Camera(**c) for c in d.get("cameras", [])],
                   lights=[Light.from_dict(lt) for lt in d.get("lights", [])])
