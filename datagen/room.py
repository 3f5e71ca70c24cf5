"""The room around the table: drawing one (:func:`draw_room`) and the visual meshes both
renderers show of it (:func:`room_parts`), so PyBullet and Blender draw one geometry.

A :class:`~datagen.scene.Room` is a finite table top (its top face exactly at z = 0, the
support's surface) on four legs, a floor at minus the table's height, four walls and a few
unlabelled backdrop boxes: furniture standing on the floor and small things on the table, all
outside the square the foam and its height maps use (nothing rises above z = 0 there). It is
visual only: physics keeps its infinite plane at z = 0, so drops, foam, ray tests and grasp
replays are the same with or without a room.

:func:`room_parts` gives :class:`RoomPart` meshes: ``vertices`` (V, 3) float64 world metres,
``faces`` (F, 3) int64 (counter-clockwise seen from outside; the walls' and floor's visible
faces look into the room), ``normals`` (V, 3) float64 unit, ``uvs`` (V, 2) float64, the
surface's metres divided by its texture's span (:func:`datagen.textures.texture_span`; the
textures repeat), a texture name (None: plain colour), an RGBA colour in 0..1
multiplied into it and whether it casts shadows. Every surface is a box (walls and floor are
slabs behind their visible face), split so no triangle edge exceeds ``GRID`` metres. The walls
cast no shadow: a view's light (:class:`~datagen.scene.Light`: a window's daylight or a lamp)
comes from inside the room or through a window, never from behind a wall, and its sky stands for
the room's diffuse light, so the walls leave the table lit as the open plane was (PyBullet's
shadow map does not reach them either).
"""
from __future__ import annotations

import colorsys
from dataclasses import dataclass, fields

import numpy as np

from datagen import meshes
from datagen.scene import Backdrop, Camera, Room, Setup
from datagen.textures import VARIANTS, texture_span

TABLE_LENGTH, TABLE_WIDTH = (0.7, 1.6), (0.6, 1.0)  # m, x and y; raised where the clear square needs it
TABLE_MARGIN = 0.08  # m of table beyond the clear square, at least
TABLE_THICKNESS, TABLE_HEIGHT = (0.02, 0.05), (0.7, 0.8)
WALL_DISTANCE = (1.2, 3.5)  # m from the origin; narrowed to lie beyond the cameras and within their far plane
WALL_HEIGHT = (2.4, 2.8)
CAMERA_MARGIN = 0.15  # m between the farthest camera and a wall
TARGET_REACH = 0.3  # m from the origin to the farthest look-at point (a bin's drop-area corner)
CAMERA_FAR = next(f.default for f in fields(Camera) if f.name == "far")
BACKDROPS = (0, 5)
LEG, LEG_INSET, LEG_SHADE = 0.05, 0.05, 0.6  # leg side, inset from the top's edges (m), shade of the top's colour
SLAB = 0.05  # m: thickness of the floor and wall slabs
GRID = 0.5  # m: longest triangle edge of a room surface
TABLE_KINDS = {"laminate": 0.5, "paint": 0.2, "planks": 0.1, "wood": 0.1, "speckle": 0.1}
FLOOR_KINDS = {"parquet": 0.25, "planks": 0.25, "carpet": 0.2, "tiles": 0.2, "concrete": 0.1}
WALL_KINDS = {"paint": 0.75, "concrete": 0.15, "tiles": 0.1}
FURNITURE_KINDS = {"laminate": 0.4, "paint": 0.3, None: 0.3}
TINTED = {"paint", "carpet"}  # kinds whose nearly grey image takes its hue from the surface's colour


@dataclass
class Clearance:
    """What a room makes space for: ``clear_half`` (m), the half side of the square about the
    origin where nothing may rise above the table top (the foam region and the bin); views
    ``distance`` m (low, high) from a look-at point within ``TARGET_REACH`` of the origin,
    ``elevation`` degrees (low, high) above the table, with the far plane ``far`` m."""

    clear_half: float
    elevation: tuple[float, float]
    distance: tuple[float, float]
    far: float = CAMERA_FAR

    @property
    def reach(self) -> float:
        """The farthest a camera gets from the origin horizontally (m)."""
        return float(self.distance[1] * np.cos(np.radians(self.elevation[0])) + TARGET_REACH)

    @property
    def low(self) -> float:
        """The lowest a camera gets above the table top (m)."""
        return float(self.distance[0] * np.sin(np.radians(self.elevation[0])))

    def farthest_wall(self, table_height: float) -> float:
        """The largest wall distance (m) whose foot every view facing it squarely sees within the
        far plane: the foot's planar depth ``d + (TARGET_REACH + D) cos(e) + table_height sin(e)``
        stays under ``far`` for the farthest distance d at every elevation e of the range."""
        e = np.radians(np.linspace(*self.elevation, 64))
        limit = (self.far - self.distance[1] - table_height * np.sin(e)) / np.maximum(np.cos(e), 1e-9)
        return float(limit.min() - TARGET_REACH)


@dataclass
class RoomPart:
    """One visual surface of a room (shapes and units in the module docstring)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    texture: str | None
    color: list[float]
    shadow: bool = True  # casts shadows (walls do not, see the module docstring)


def _pick(rng: np.random.Generator, weights: dict) -> str | None:
    keys = list(weights)
    return keys[int(rng.choice(len(keys), p=np.array(list(weights.values())) / sum(weights.values())))]


def _texture(rng: np.random.Generator, kind: str | None) -> str | None:
    return None if kind is None else f"{kind}/{int(rng.integers(VARIANTS)):02d}"


def _hsv(h: float, s: float, v: float) -> list[float]:
    return [float(c) for c in colorsys.hsv_to_rgb(h, s, v)] + [1.0]


def _tint(rng: np.random.Generator, spread: float) -> list[float]:
    """A near-white colour (each channel 1 - U(0, spread)) for a texture that has its own colours."""
    return [float(c) for c in 1 - rng.uniform(0, spread, 3)] + [1.0]


def _surface_color(rng: np.random.Generator, kind: str | None, where: str) -> list[float]:
    """The colour of a ``where`` surface (table, floor, wall, furniture) of texture ``kind``:
    a near-white tint over a coloured texture; paint and carpet get their hue here."""
    if kind not in TINTED and kind is not None:
        return _tint(rng, 0.25 if where == "floor" else 0.12)
    if kind == "carpet":
        return _hsv(rng.random(), rng.uniform(0.1, 0.45), rng.uniform(0.3, 0.75))
    if where == "wall":  # white, cream and pale pastel paint
        return _hsv(rng.random(), rng.uniform(0.0, 0.2), rng.uniform(0.8, 1.0))
    grey = rng.choice([rng.uniform(0.85, 0.98), rng.uniform(0.55, 0.8), rng.uniform(0.1, 0.3)])
    return _hsv(rng.random(), rng.uniform(0.0, 0.08), float(grey))  # white, grey or black melamine / resin


def _range(rng: np.random.Generator, span: tuple[float, float], least: float) -> float:
    """Uniform over ``span`` raised to at least ``least``."""
    lo = max(span[0], least)
    return float(rng.uniform(lo, max(span[1], lo)))


def _clear_half(setup: Setup, clearance: Clearance) -> float:
    """Half side of the square to keep clear: the clearance's, or the bin's outer half size."""
    halves, _ = setup.bin_boxes()
    return max([clearance.clear_half, *(halves[0][:2] if halves else [])])


def draw_room(rng: np.random.Generator, setup: Setup, clearance: Clearance) -> Room:
    """A random room around ``setup``: its table covers the clear square of ``clearance`` with a
    margin; its walls stand beyond the cameras and, where they can, within their far plane (a
    corner seen along a diagonal from the lowest, farthest views may lie beyond it)."""
    clear = _clear_half(setup, clearance)
    least = 2 * (clear + TABLE_MARGIN)
    table = [_range(rng, TABLE_LENGTH, least), _range(rng, TABLE_WIDTH, least), float(rng.uniform(*TABLE_THICKNESS)),
             float(rng.uniform(*TABLE_HEIGHT))]
    near = max(WALL_DISTANCE[0], clearance.reach + CAMERA_MARGIN, max(table[:2]) / 2 + CAMERA_MARGIN)
    far = min(WALL_DISTANCE[1], clearance.farthest_wall(table[3]))
    walls = [float(rng.uniform(near, max(near, far))) for _ in range(4)]
    kinds = [_pick(rng, k) for k in (TABLE_KINDS, FLOOR_KINDS, WALL_KINDS)]
    looks = [(_texture(rng, kind), _surface_color(rng, kind, where))
             for kind, where in zip(kinds, ("table", "floor", "wall"))]
    room = Room(table=table, table_texture=looks[0][0], table_color=looks[0][1], floor_texture=looks[1][0],
                floor_color=looks[1][1], walls=walls, wall_height=float(rng.uniform(*WALL_HEIGHT)),
                wall_texture=looks[2][0], wall_color=looks[2][1])
    for _ in range(int(rng.integers(BACKDROPS[0], BACKDROPS[1] + 1))):
        box = _furniture(rng, room, clearance) if rng.random() < 0.65 else _clutter(rng, room, clear, clearance)
        if box is not None:
            room.backdrops.append(box)
    return room


def _outside(centre, radius: float, half_x: float, half_y: float) -> bool:
    """Whether a disc (``centre`` xy, ``radius``) lies wholly outside the rectangle +-half about the origin."""
    return float(np.hypot(max(abs(centre[0]) - half_x, 0.0), max(abs(centre[1]) - half_y, 0.0))) > radius


def _furniture(rng: np.random.Generator, room: Room, clearance: Clearance, tries: int = 10) -> Backdrop | None:
    """A cabinet, shelf or chair-like box against a random wall, clear of the table; where a
    camera may come near it, lower than the table top (cameras stay above it). None when no
    try fits."""
    length, width, _, height = room.table
    for _ in range(tries):
        wall = int(rng.integers(4))
        size = [rng.uniform(0.4, 1.4), rng.uniform(0.3, 0.6), rng.uniform(0.4, 1.9)]  # along, depth, up
        axis, sign = wall // 2, (-1.0, 1.0)[wall % 2]
        side = room.walls[2:] if axis == 0 else room.walls[:2]  # the walls the box's wall runs between
        if side[0] + side[1] < size[0] + 0.1:
            continue
        centre = np.zeros(2)
        centre[axis] = sign * (room.walls[wall] - size[1] / 2 - rng.uniform(0.0, 0.1))
        centre[1 - axis] = rng.uniform(-side[0] + size[0] / 2, side[1] - size[0] / 2)
        yaw = (np.pi / 2 if axis == 0 else 0.0) + rng.normal(0, 0.05)
        radius = float(np.hypot(size[0], size[1])) / 2
        if not _outside(centre, radius, length / 2 + 0.05, width / 2 + 0.05):
            continue
        if float(np.linalg.norm(centre)) - radius < clearance.reach:
            size[2] = min(size[2], height - 0.05)
        kind = _pick(rng, FURNITURE_KINDS)
        half = [size[0] / 2, size[1] / 2, size[2] / 2]
        return Backdrop(centre=[float(centre[0]), float(centre[1]), float(half[2] - height)],
                        half=[float(h) for h in half], yaw=float(yaw), color=_furniture_color(rng, kind),
                        texture=_texture(rng, kind))
    return None


def _furniture_color(rng: np.random.Generator, kind: str | None) -> list[float]:
    if kind is not None:
        return _surface_color(rng, kind, "furniture")
    return _hsv(rng.random(), rng.uniform(0.0, 0.35), rng.uniform(0.1, 0.9))  # muted: furniture, not toys


def _clutter(rng: np.random.Generator, room: Room, clear: float, clearance: Clearance,
             tries: int = 20) -> Backdrop | None:
    """A small box (a book, a carton, a device) on the table top outside the clear square and
    lower than the lowest camera; None when no try fits."""
    length, width = room.table[:2]
    size = rng.uniform(0.04, 0.14, 2)
    tall = float(rng.uniform(0.02, max(0.03, min(0.1, clearance.low - 0.05))))
    radius = float(np.hypot(*size)) / 2
    for _ in range(tries):
        centre = rng.uniform([-length / 2 + radius, -width / 2 + radius], [length / 2 - radius, width / 2 - radius])
        if _outside(centre, radius + 0.02, clear, clear):
            return Backdrop(centre=[float(centre[0]), float(centre[1]), tall / 2], half=[float(size[0] / 2),
                            float(size[1] / 2), tall / 2], yaw=float(rng.uniform(0, np.pi)),
                            color=_hsv(rng.random(), rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.0)), texture=None)
    return None


def _box(name: str, size, centre, yaw: float, texture: str | None, color, shadow: bool = True) -> RoomPart:
    """A box part of edge lengths ``size`` turned by ``yaw`` about z, at ``centre``, with the box's
    own metric UVs (:func:`datagen.meshes.box`: per face, u along its longer side; one UV per
    vertex) rescaled to the texture's span."""
    mesh = meshes.box(size, max_edge=GRID).transformed(meshes.rotation("z", yaw), centre)
    span = 1.0 if texture is None else texture_span(texture)
    return RoomPart(name, mesh.vertices, mesh.faces, mesh.normals, mesh.uvs * (meshes.UV_TILE / span), texture,
                    list(color), shadow)


def room_parts(room: Room) -> list[RoomPart]:
    """The room's visual surfaces: table top, legs, floor, walls, then one per backdrop."""
    length, width, thick, height = room.table
    x0, x1, y0, y1 = -room.walls[0], room.walls[1], -room.walls[2], room.walls[3]
    legs = [c * LEG_SHADE for c in room.table_color[:3]] + [1.0]
    leg_x, leg_y = length / 2 - LEG_INSET - LEG / 2, width / 2 - LEG_INSET - LEG / 2
    parts = [_box("table", [length, width, thick], [0.0, 0.0, -thick / 2], 0.0, room.table_texture, room.table_color)]
    parts += [_box(f"leg{k}", [LEG, LEG, height - thick], [sx * leg_x, sy * leg_y, -(height + thick) / 2], 0.0,
                   room.table_texture, legs) for k, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1)))]
    parts.append(_box("floor", [x1 - x0, y1 - y0, SLAB], [(x0 + x1) / 2, (y0 + y1) / 2, -height - SLAB / 2], 0.0,
                      room.floor_texture, room.floor_color))
    up, mid = room.wall_height + SLAB, -height + room.wall_height / 2 - SLAB / 2
    for k, at in enumerate((x0, x1)):
        parts.append(_box(f"wall{k}", [SLAB, y1 - y0 + 2 * SLAB, up], [at + (k - 0.5) * SLAB, (y0 + y1) / 2, mid],
                          0.0, room.wall_texture, room.wall_color, shadow=False))
    for k, at in enumerate((y0, y1)):
        parts.append(_box(f"wall{k + 2}", [x1 - x0 + 2 * SLAB, SLAB, up], [(x0 + x1) / 2, at + (k - 0.5) * SLAB, mid],
                          0.0, room.wall_texture, room.wall_color, shadow=False))
    parts += [_box(f"backdrop{k}", [2 * h for h in b.half], b.centre, b.yaw, b.texture, b.color)
              for k, b in enumerate(room.backdrops)]
    return parts
