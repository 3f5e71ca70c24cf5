"""Triangle-mesh primitives built in numpy, and the OBJ writer for the object library.

A :class:`Mesh` holds ``vertices`` (V, 3) float64 metres, ``faces`` (F, 3) int64 vertex indices
(counter-clockwise seen from outside) and ``normals`` (V, 3) float64 unit vertex normals. An
object is a list of parts; each part is written as its own ``o`` group, which PyBullet turns into
one convex hull of a compound collision shape, so concave objects (a hammer, a banana, a mug's
handle) collide as their parts and not as one hull.

Texture coordinates: ``uvs`` (T, 2) float64 and ``uv_faces`` (F, 3) int64 indices into ``uvs``
for each face corner (OBJ's ``f v/vt/vn``), kept apart from the vertex indices so that a surface
of revolution or a tube can end its texture at a seam (column ``segments`` of its UV grid) without
a second vertex there. UVs are metric, in tiles of ``UV_TILE`` metres of surface (a texture
repeats every tile, u to the right and v up as seen from outside), and centred on the middle of a
face or profile (UV 0.5, 0.5), so the same image prints at the same size on every object:

- ``box``: per face, planar; u along the face's longer side.
- ``revolve`` (cylinders, vessels, ellipsoids): u = angle x the profile's largest radius, v = arc
  length along the profile, centred on the part of the profile that rises (a vessel's outer wall);
  its caps (and ``tube``'s) planar, as every flat disc.
- ``tube``: u = arc length along the path, v = angle x its largest radius (prints run along it).
- ``prism``: planar on top and bottom, along the outline and up on the sides.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from manifests import atomic

UV_TILE = 0.15  # metres of surface one texture tile spans


@dataclass
class Mesh:
    """One mesh part, with texture coordinates or without (None); see the module docstring for
    shapes and units."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray | None = None
    uv_faces: np.ndarray | None = None

    def transformed(self, rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> Mesh:
        """This mesh rotated by the 3x3 ``rotation`` and then moved by ``translation`` (UVs kept)."""
        r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
        return Mesh(self.vertices @ r.T + np.asarray(translation, dtype=np.float64), self.faces,
                    self.normals @ r.T, self.uvs, self.uv_faces)

    def scaled(self, factors) -> Mesh:
        """This mesh scaled per axis (normals follow the inverse transpose; UVs, which are metric,
        by the factors' geometric mean: exact for a uniform scale)."""
        s = np.broadcast_to(np.asarray(factors, dtype=np.float64), (3,))
        normals = self.normals / s
        uvs = None if self.uvs is None else self.uvs * float(np.prod(np.abs(s))) ** (1 / 3)
        return Mesh(self.vertices * s, self.faces, normals / np.linalg.norm(normals, axis=1, keepdims=True),
                    uvs, self.uv_faces)


def rotation(axis: str, angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` radians about the world ``axis`` ('x', 'y' or 'z')."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def box(size, max_edge: float = 0.02) -> Mesh:
    """Axis-aligned box of edge lengths ``size`` centred at the origin, flat-shaded; faces are
    gridded so no triangle edge exceeds ``max_edge`` (small triangles rasterise cheaply)."""
    h = np.asarray(size, dtype=np.float64) / 2
    parts = []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        nu, nv = (max(1, int(np.ceil(2 * h[a] / max_edge))) for a in (u, v))
        gu, gv = np.meshgrid(np.linspace(-h[u], h[u], nu + 1), np.linspace(-h[v], h[v], nv + 1), indexing="ij")
        i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
        a = (i * (nv + 1) + j).ravel()
        quads = np.stack([a, a + nv + 1, a + nv + 2, a + 1], axis=1)
        # UV u along the face's longer side; (u, v, normal) right-handed, so prints read unmirrored.
        along, across, turn = (gu, gv, 1.0) if h[u] >= h[v] else (gv, gu, -1.0)
        for sign in (-1.0, 1.0):
            verts = np.zeros((gu.size, 3))
            verts[:, axis], verts[:, u], verts[:, v] = sign * h[axis], gu.ravel(), gv.ravel()
            q = quads if sign > 0 else quads[:, ::-1]
            faces = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
            normal = np.zeros(3)
            normal[axis] = sign
            uvs = _planar_uvs(sign * turn * along.ravel(), across.ravel())
            parts.append(Mesh(verts, faces, np.tile(normal, (len(verts), 1)), uvs, faces))
    return merge(parts)


def _planar_uvs(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N, 2) UVs of points at in-plane coordinates ``x`` (to the right) and ``y`` (up), metres."""
    return np.c_[x, y] / UV_TILE + 0.5


def _grid_faces(rows: int, segments: int, wrap: bool) -> np.ndarray:
    """Triangles of a grid of ``rows`` rings of ``segments`` points (row-major), each quad split in
    two; ``wrap``: the last column joins the first (vertex indices), else a grid of
    ``segments + 1`` columns whose last one repeats the first (UV indices: the texture's seam)."""
    columns = segments if wrap else segments + 1
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(segments), indexing="ij")
    a = i * columns + j
    b = i * columns + (j + 1) % columns
    c, d = a + columns, b + columns
    return np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])


def _ring_uvs(along: np.ndarray, centre: float, radius: float, segments: int, lengthwise: bool) -> np.ndarray:
    """UVs of a (rows x (segments + 1)) grid around an axis, ``along`` the rows' arc lengths (metres)
    with ``centre`` at the middle of the tile: u = angle x ``radius`` and v = along, or with
    ``lengthwise`` u = along and v = -angle x radius (prints run along a tube)."""
    around = np.linspace(0, 2 * np.pi * radius, segments + 1)[None, :]
    along = (along - centre)[:, None]
    uv = (along, -around) if lengthwise else (around, along)
    return np.stack(np.broadcast_arrays(*uv), axis=-1).reshape(-1, 2) / UV_TILE + 0.5


def _resample(profile: np.ndarray, max_edge: float) -> np.ndarray:
    """Profile points with extra points inserted so no step is longer than ``max_edge``."""
    out = [profile[:1]]
    for p, q in zip(profile[:-1], profile[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(q - p) / max_edge)))
        out.append(p + (q - p) * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(out)


def _disc(center_z: float, radius: float, segments: int, up: bool) -> Mesh:
    ang = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.c_[radius * np.cos(ang), radius * np.sin(ang), np.full(segments, center_z)]
    verts = np.vstack([[0.0, 0.0, center_z], ring])
    idx = np.arange(segments)
    faces = np.c_[np.zeros(segments, dtype=np.int64), 1 + idx, 1 + (idx + 1) % segments]
    if not up:
        faces = faces[:, [0, 2, 1]]
    normals = np.tile([0.0, 0.0, 1.0 if up else -1.0], (segments + 1, 1))
    return Mesh(verts, faces, normals, _planar_uvs(verts[:, 0] if up else -verts[:, 0], verts[:, 1]), faces)


def revolve(profile, segments: int = 24, cap_bottom: bool = False, cap_top: bool = False,
            max_edge: float = 0.01) -> Mesh:
    """Surface of revolution about z of ``profile`` [(radius, z), ...] listed bottom to top.

    The outer side faces away from the axis when z increases along the profile; a profile that
    goes up the outside and back down the inside makes a walled vessel (cup, bowl, mug).
    Zero radii close the surface at the axis. Caps are flat discs at the first/last point.
    Profile steps longer than ``max_edge`` are subdivided.
    """
    prof = _resample(np.asarray(profile, dtype=np.float64), max_edge)
    r, z = prof[:, 0], prof[:, 1]
    ang = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ca, sa = np.cos(ang), np.sin(ang)
    verts = np.stack([r[:, None] * ca, r[:, None] * sa, np.broadcast_to(z[:, None], (len(r), segments))],
                     axis=-1).reshape(-1, 3)
    tangent = np.gradient(prof, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    nr, nz = tangent[:, 1], -tangent[:, 0]
    normals = np.stack([nr[:, None] * ca, nr[:, None] * sa, np.broadcast_to(nz[:, None], (len(r), segments))],
                       axis=-1).reshape(-1, 3)
    faces = _grid_faces(len(r), segments, wrap=True)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(prof, axis=0), axis=1))]
    rising = np.flatnonzero(np.diff(z) > 0)  # the outside going up: a vessel's print sits on its outer wall
    centre = (arc[rising[0]] + arc[rising[-1] + 1]) / 2 if len(rising) else arc[-1] / 2
    parts = [Mesh(verts, faces, normals, _ring_uvs(arc, centre, float(r.max()), segments, lengthwise=False),
                  _grid_faces(len(r), segments, wrap=False))]
    if cap_bottom and r[0] > 0:
        parts.append(_disc(z[0], r[0], segments, up=False))
    if cap_top and r[-1] > 0:
        parts.append(_disc(z[-1], r[-1], segments, up=True))
    return merge(parts)


def cylinder(radius: float, length: float, segments: int = 24) -> Mesh:
    """Closed cylinder along z, centred at the origin (flat caps, smooth side)."""
    h = length / 2
    return revolve([(radius, -h), (radius, h)], segments, cap_bottom=True, cap_top=True)


def ellipsoid(radii, rings: int = 12, segments: int = 24) -> Mesh:
    """Ellipsoid with semi-axes ``radii`` centred at the origin."""
    t = np.linspace(0, np.pi, rings + 1)
    return revolve(np.c_[np.sin(t), -np.cos(t)], segments, max_edge=np.inf).scaled(radii)


def tube(path, radii, segments: int = 16) -> Mesh:
    """Closed tube of circular section with ``radii`` (P,) swept along the polyline ``path`` (P, 3)."""
    pts = np.asarray(path, dtype=np.float64)
    rad = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(pts),))
    tangent = np.gradient(pts, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0]) if abs(tangent[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    frames_u, frames_v = [], []
    for t in tangent:
        u = np.cross(ref, t)
        u /= np.linalg.norm(u)
        frames_u.append(u)
        frames_v.append(np.cross(t, u))
        ref = np.cross(t, u)
    fu, fv = np.array(frames_u), np.array(frames_v)
    ang = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.cos(ang)[None, :, None] * fu[:, None] + np.sin(ang)[None, :, None] * fv[:, None]
    verts = (pts[:, None] + rad[:, None, None] * ring).reshape(-1, 3)
    faces = _grid_faces(len(pts), segments, wrap=True)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    side = Mesh(verts, faces, ring.reshape(-1, 3),
                _ring_uvs(arc, arc[-1] / 2, float(rad.max()), segments, lengthwise=True),
                _grid_faces(len(pts), segments, wrap=False))
    caps = []
    for k, sign in ((0, -1.0), (len(pts) - 1, 1.0)):
        ring_k = pts[k] + rad[k] * ring[k]
        cv = np.vstack([pts[k], ring_k])
        idx = np.arange(segments)
        cf = np.c_[np.zeros(segments, dtype=np.int64), 1 + idx, 1 + (idx + 1) % segments]
        cf = cf if sign > 0 else cf[:, [0, 2, 1]]
        flat = np.vstack([[0.0, 0.0], rad[k] * np.c_[np.cos(ang), np.sin(ang)]])
        caps.append(Mesh(cv, cf, np.tile(sign * tangent[k], (segments + 1, 1)),
                         _planar_uvs(sign * flat[:, 0], flat[:, 1]), cf))
    return merge([side] + caps)


def prism(outline, thickness: float) -> Mesh:
    """A flat slab: the convex 2-D ``outline`` [(x, y), ...] (counter-clockwise) extruded along z."""
    pts = np.asarray(outline, dtype=np.float64)
    n = len(pts)
    h = thickness / 2
    top_faces = np.array([[0, k, k + 1] for k in range(1, n - 1)])
    bottom_faces = top_faces[:, [0, 2, 1]]
    top = Mesh(np.c_[pts, np.full(n, h)], top_faces, np.tile([0.0, 0.0, 1.0], (n, 1)),
               _planar_uvs(pts[:, 0], pts[:, 1]), top_faces)
    bottom = Mesh(np.c_[pts, np.full(n, -h)], bottom_faces, np.tile([0.0, 0.0, -1.0], (n, 1)),
                  _planar_uvs(-pts[:, 0], pts[:, 1]), bottom_faces)
    sides, start = [], 0.0
    for k in range(n):
        p, q = pts[k], pts[(k + 1) % n]
        edge = q - p
        length = float(np.linalg.norm(edge))
        normal = np.array([edge[1], -edge[0], 0.0]) / length
        verts = np.array([[*p, -h], [*q, -h], [*q, h], [*p, h]])
        quad = np.array([[0, 1, 2], [0, 2, 3]])
        uvs = _planar_uvs(np.array([start, start + length, start + length, start]), verts[:, 2])
        sides.append(Mesh(verts, quad, np.tile(normal, (4, 1)), uvs, quad))
        start += length
    return merge([top, bottom] + sides)


def merge(parts: list[Mesh]) -> Mesh:
    """One mesh holding all ``parts`` (their faces re-indexed; UVs kept when every part has them)."""
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    uvs = uv_faces = None
    if all(p.uvs is not None for p in parts):
        uv_offsets = np.cumsum([0] + [len(p.uvs) for p in parts[:-1]])
        uvs = np.vstack([p.uvs for p in parts])
        uv_faces = np.vstack([p.uv_faces + o for p, o in zip(parts, uv_offsets)]).astype(np.int64)
    return Mesh(np.vstack([p.vertices for p in parts]),
                np.vstack([p.faces + o for p, o in zip(parts, offsets)]).astype(np.int64),
                np.vstack([p.normals for p in parts]), uvs, uv_faces)


def bounds(parts: list[Mesh]) -> np.ndarray:
    """(2, 3) min and max corner over all parts."""
    v = np.vstack([p.vertices for p in parts])
    return np.stack([v.min(axis=0), v.max(axis=0)])


def obj_text(parts: list[Mesh]) -> str:
    """Wavefront OBJ text with one ``o`` group per part (6 decimals: sub-micrometre), with ``vt``
    texture coordinates and ``f v/vt/vn`` faces for parts that have UVs (``f v//vn`` otherwise)."""
    lines, offset, uv_offset = [], 1, 1
    for k, part in enumerate(parts):
        lines.append(f"o part{k}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in part.vertices]
        lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in part.normals]
        if part.uvs is None:
            lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in part.faces + offset]
        else:
            lines += [f"vt {u:.5f} {v:.5f}" for u, v in part.uvs]
            lines += ["f " + " ".join(f"{a}/{t}/{a}" for a, t in zip(corners, uv_corners))
                      for corners, uv_corners in zip(part.faces + offset, part.uv_faces + uv_offset)]
            uv_offset += len(part.uvs)
        offset += len(part.vertices)
    return "\n".join(lines) + "\n"


def write_obj(path: Path, parts: list[Mesh]) -> None:
    """Write ``parts`` as an OBJ file, atomically."""
    atomic.write_bytes(path, obj_text(parts).encode())
