"""The shared scene builder: a :class:`datagen.scene.Scene` -> bodies in a PyBullet client.

Used by the generator (drop, foam, render) and by the grasp replay, so that a scene recorded in
an image's ``meta["scene"]`` can be rebuilt exactly::

    import pybullet
    from datagen.assets import Library
    from datagen.builder import build_world
    client = pybullet.connect(pybullet.DIRECT)
    world = build_world(scene, client, Library())
    world.objects[k]          # body id of scene.objects[k]

Bodies: the support (an infinite collision plane shown as a textured 3 x 3 m quad, or, with a
room, not shown itself but under the room's visual-only surfaces (:mod:`datagen.room`), plus a
five-box tray for ``bin``), one body per object at its recorded pose (dynamic, ``mass``; a
recoloured object shows its ``color`` times its procedural ``texture``, when it has one: the
TinyRenderer multiplies the two), and the foam: visual-only meshes of all its spheres (three
shades) and of the filler surface below them. ``foam_bodies=True`` adds each sphere as a rigid
body too (radius rounded to 0.1 mm), for interaction (grasping). Collision shapes of OBJ objects
are one convex hull per mesh part, so a cup or bowl collides as if closed; the foam is placed on
the visual surfaces (it may lie inside such a hull).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as pb

from datagen.assets import Library
from datagen.mesh_lists import MESH_LISTS
from datagen.object_textures import object_texture_path
from datagen.room import room_parts
from datagen.scene import Foam, Room, Scene, SceneObject, Setup
from datagen.textures import texture_path

PLANE_HALF = 1.5
PLANE_TILES = 4
FOAM_SHADES = (0.86, 0.94, 1.0)
FILLER_SHADE = 0.7
SPHERES_PER_MESH = 4096
FOAM_DENSITY = 30.0  # kg/m^3, expanded polystyrene
ROLLING_FRICTION = 0.005  # m: enough to stop balls and bowls from rolling and rocking for seconds


@dataclass
class World:
    """Body ids of a built scene in PyBullet ``client``: ``objects[k]`` is ``scene.objects[k]``,
    ``foam`` the foam's visual meshes, ``foam_spheres[k]`` the rigid body of ``foam.spheres[k]``
    (when built with ``foam_bodies``)."""

    client: int
    objects: list[int]
    support: list[int]
    foam: list[int] = field(default_factory=list)
    foam_spheres: list[int] = field(default_factory=list)
    view: Any = field(default=None, repr=False, compare=False)  # its camera (datagen.pybullet_view.view_of)


def _icosphere() -> tuple[np.ndarray, np.ndarray]:
    phi = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, phi, 0], [1, phi, 0], [-1, -phi, 0], [1, -phi, 0], [0, -1, phi], [0, 1, phi],
                  [0, -1, -phi], [0, 1, -phi], [phi, 0, -1], [phi, 0, 1], [-phi, 0, -1], [-phi, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


def mesh_visual(client: int, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, rgba,
                uvs: np.ndarray | None = None) -> int:
    """A visual shape showing one triangle mesh (passed in reused lists, see :mod:`datagen.mesh_lists`)."""
    extra = {} if uvs is None else {"uvs": MESH_LISTS.rows("uvs", uvs)}
    return pb.createVisualShape(pb.GEOM_MESH, vertices=MESH_LISTS.rows("vertices", vertices),
                                indices=MESH_LISTS.flat("indices", faces),
                                normals=MESH_LISTS.rows("normals", normals), rgbaColor=list(rgba),
                                physicsClientId=client, **extra)


def mesh_body(client: int, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, rgba) -> int:
    """A static, visual-only body showing one triangle mesh (world coordinates)."""
    return pb.createMultiBody(0, -1, mesh_visual(client, vertices, faces, normals, rgba), physicsClientId=client)


def _plane(setup: Setup, client: int, library: Library) -> int:
    """The collision plane at z = 0, shown as the textured 3 x 3 m quad (a set-up without a room)."""
    h = PLANE_HALF
    quad = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]])
    uvs = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) * PLANE_TILES
    visual = mesh_visual(client, quad, np.array([[0, 1, 2], [0, 2, 3]]), np.tile([0.0, 0.0, 1.0], (4, 1)),
                         setup.plane_color, uvs=uvs)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client), visual,
                               physicsClientId=client)
    texture = pb.loadTexture(str(texture_path(setup.texture, library.cache_dir)), physicsClientId=client)
    pb.changeVisualShape(plane, -1, textureUniqueId=texture, physicsClientId=client)
    return plane


def _room(room: Room, client: int, library: Library, textures: dict[str, int]) -> list[int]:
    """The collision plane at z = 0 with its own visual hidden (alpha 0; the table top shows z = 0),
    then one static, visual-only body per surface of :func:`datagen.room.room_parts`."""
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    pb.changeVisualShape(plane, -1, rgbaColor=[1.0, 1.0, 1.0, 0.0], physicsClientId=client)
    bodies = [plane]
    for part in room_parts(room):
        visual = mesh_visual(client, part.vertices, part.faces, part.normals, part.color, uvs=part.uvs)
        bodies.append(pb.createMultiBody(0, -1, visual, physicsClientId=client))
        if part.texture is not None:
            texture = _texture(client, texture_path(part.texture, library.cache_dir), textures)
            pb.changeVisualShape(bodies[-1], -1, textureUniqueId=texture, physicsClientId=client)
    return bodies


def _support(setup: Setup, client: int, library: Library, textures: dict[str, int]) -> list[int]:
    bodies = [_plane(setup, client, library)] if setup.room is None else _room(setup.room, client, library, textures)
    if setup.kind == "bin":
        halves, centres = setup.bin_boxes()
        n = len(halves)
        col = pb.createCollisionShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=centres,
                                           physicsClientId=client)
        vis = pb.createVisualShapeArray([pb.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=centres,
                                        rgbaColors=[setup.bin_color] * n, physicsClientId=client)
        bodies.append(pb.createMultiBody(0, col, vis, physicsClientId=client))
    return bodies


def _texture(client: int, path, loaded: dict[str, int]) -> int:
    """The id of the image at ``path`` in ``client``, loaded once per build (``loaded``: path -> id)."""
    key = str(path)
    if key not in loaded:
        loaded[key] = pb.loadTexture(key, physicsClientId=client)
    return loaded[key]


def _object(obj: SceneObject, client: int, library: Library, textures: dict[str, int]) -> int:
    asset = library.resolve(obj.mesh_id)
    if asset.is_urdf:
        body = pb.loadURDF(str(asset.path), obj.position, obj.orientation, globalScaling=float(obj.scale[0]),
                           physicsClientId=client)
        links = range(-1, pb.getNumJoints(body, physicsClientId=client))
    else:
        col = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(asset.path), meshScale=obj.scale,
                                      physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_MESH, fileName=str(asset.path), meshScale=obj.scale,
                                   physicsClientId=client)
        body = pb.createMultiBody(obj.mass, col, vis, obj.position, obj.orientation, physicsClientId=client)
        links = range(-1, 0)
    pb.resetBasePositionAndOrientation(body, obj.position, obj.orientation, physicsClientId=client)
    looks = {} if obj.color is None else {"rgbaColor": obj.color}
    if obj.texture is not None:
        looks["textureUniqueId"] = _texture(client, object_texture_path(obj.texture, library.cache_dir), textures)
    for link in links:
        pb.changeDynamics(body, link, mass=obj.mass if link == -1 else -1, lateralFriction=0.8,
                          rollingFriction=ROLLING_FRICTION, spinningFriction=ROLLING_FRICTION, restitution=0.05,
                          linearDamping=0.1, angularDamping=0.3, physicsClientId=client)
        if looks:
            pb.changeVisualShape(body, link, physicsClientId=client, **looks)
    return body


def add_foam(world: World, foam: Foam, *, bodies: bool = False) -> None:
    """Add the foam's visual meshes (and, with ``bodies``, one rigid body per sphere) to ``world``."""
    client, spheres = world.client, foam.spheres
    unit_v, unit_f = _icosphere()
    shade = np.random.default_rng(foam.seed).integers(len(FOAM_SHADES), size=len(spheres))
    for k, factor in enumerate(FOAM_SHADES):
        group = spheres[shade == k]
        for start in range(0, len(group), SPHERES_PER_MESH):
            part = group[start:start + SPHERES_PER_MESH]
            verts = (unit_v[None] * part[:, None, 3:4] + part[:, None, :3]).reshape(-1, 3)
            faces = (unit_f[None] + len(unit_v) * np.arange(len(part))[:, None, None]).reshape(-1, 3)
            rgba = [c * factor for c in foam.color[:3]] + [1.0]
            world.foam.append(mesh_body(client, verts, faces, np.tile(unit_v, (len(part), 1)), rgba))
    if foam.filler is not None and len(foam.filler[1]):
        verts, faces = foam.filler
        world.foam.append(mesh_body(client, verts, faces, vertex_normals(verts, faces),
                                    [c * FILLER_SHADE for c in foam.color[:3]] + [1.0]))
    if bodies:
        radii = np.round(spheres[:, 3], 4)
        ids = np.zeros(len(spheres), dtype=np.int64)
        for r in np.unique(radii):
            which = np.flatnonzero(radii == r)
            col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=float(r), physicsClientId=client)
            mass = FOAM_DENSITY * 4 / 3 * np.pi * r ** 3
            for start in range(0, len(which), SPHERES_PER_MESH):
                part = which[start:start + SPHERES_PER_MESH]
                ids[part] = np.atleast_1d(pb.createMultiBody(mass, col, -1, batchPositions=spheres[part, :3].tolist(),
                                                             useMaximalCoordinates=1, physicsClientId=client))
        world.foam_spheres = ids.tolist()


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals of a triangle mesh."""
    fn = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], fn)
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)


def build_world(scene: Scene, client: int, library: Library, *, foam: bool = True,
                foam_bodies: bool = False) -> World:
    """Create ``scene`` in PyBullet ``client`` (gravity on); ``foam=False`` leaves the foam out.

    Turns off PyBullet's cache of parsed mesh files: it is shared by every client of the process
    and never emptied, so it would keep each of the hundreds of object variants a long job draws."""
    pb.setPhysicsEngineParameter(enableFileCaching=0, physicsClientId=client)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    textures: dict[str, int] = {}
    world = World(client=client, objects=[_object(o, client, library, textures) for o in scene.objects],
                  support=_support(scene.setup, client, library, textures))
    if foam and scene.foam is not None and scene.foam.spheres is not None:
        add_foam(world, scene.foam, bodies=foam_bodies)
    return world
