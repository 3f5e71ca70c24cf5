"""Foam: 5-6 mm spheres lying in heaps, drifts and slopes over and between the objects.

Fast method (:func:`place_foam`), which simulates nothing and keeps only what can be seen or
touched:

1. ``height_maps``: depth images of the settled physics world straight down and straight up
   over the foam region (``HEIGHT_STEP`` grid, drawn through the world's
   :class:`~datagen.pybullet_view.PyBulletView`) give the top of the scene (support and objects
   as drawn) and the underside of the objects, (ny, nx) metres.
2. ``surface_profile``: the foam surface above the floor, F (ny, nx) metres (:mod:`datagen.foam_surface`):
   heaps and drifts drawn from the foam seed, or, with ``foam.cover``, a mound that buries that
   share of the objects from one end (the LAC-Net paper's single-object set-up).
3. Spheres on jittered hexagonal grains (spacing = largest diameter, so none overlap) sit at
   the surface floor + F wherever that is above the top, resting on the scene where the foam
   is thin, and under overhangs where there is room; beside a wall they are left out; where the
   foam is thinner than a diameter they thin out at random. Below them a ``filler``
   surface (a mesh 1.5 radii under the surface wherever the foam is at least two radii deep)
   stands for the buried bulk and closes the gaps between the top spheres.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from datagen.builder import World
from datagen.foam_surface import burying_profile, grid, profile, sample_grid
from datagen.pybullet_view import PyBulletView, view_of
from datagen.scene import Camera, Foam

HEIGHT_STEP = 0.0025
HEIGHT_CAMERA = 50.0
PROFILE_STEP = 0.006
PACKING = 0.6
NEIGHBOUR_LIFT = 0.42  # sqrt(r^2 - HEIGHT_STEP^2) / r: how far a sphere clears a neighbour cell's top
GRAIN_SIZE = 0.08


def height_map(view: PyBulletView, region, *, from_above: bool, objects_only: bool,
               step: float = HEIGHT_STEP) -> np.ndarray:
    """(ny, nx) heights (m) of the first surface seen straight down (``from_above``) or straight up
    over the cells of ``grid(region, step)``: 0 (from above) or inf (from below) where nothing is
    seen. Rendered from ``HEIGHT_CAMERA`` m away, so close to orthographic that the parallax
    error stays under 1 mm; row i is y cell i, column j is x cell j."""
    xs, ys = grid(region, step)
    nx, ny = len(xs), len(ys)
    K = [[HEIGHT_CAMERA / (xs[1] - xs[0]), 0, (nx - 1) / 2], [0, HEIGHT_CAMERA / (ys[1] - ys[0]), (ny - 1) / 2],
         [0, 0, 1]]
    sign = 1.0 if from_above else -1.0
    pose = np.array([[1.0, 0, 0, (xs[0] + xs[-1]) / 2], [0, -sign, 0, (ys[0] + ys[-1]) / 2],
                     [0, 0, -sign, sign * HEIGHT_CAMERA], [0, 0, 0, 1]])
    camera = Camera(K=K, width=nx, height=ny, world_from_camera=pose.tolist(), near=HEIGHT_CAMERA - 1.0,
                    far=HEIGHT_CAMERA + 1.0)
    depth = view.draw(camera, only=view.world.objects if objects_only else None).depth.astype(np.float64)
    if from_above:
        return np.where(depth > 0, HEIGHT_CAMERA - depth, 0.0)[::-1]
    return np.where(depth > 0, depth - HEIGHT_CAMERA, np.inf)


def height_maps(view: PyBulletView, region, step: float = HEIGHT_STEP) -> tuple[np.ndarray, np.ndarray]:
    """(top, bottom) (ny, nx) heights (m) over the cells of ``grid(region, step)``: ``top`` the first
    surface seen from above (support and objects), ``bottom`` the lowest object surface seen from
    below (inf where no object), so the space between the floor and an overhang is known."""
    return (height_map(view, region, from_above=True, objects_only=False, step=step),
            height_map(view, region, from_above=False, objects_only=True, step=step))


def surface_profile(foam: Foam, view: PyBulletView, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The foam surface F on the grid ``xs`` x ``ys``: heaped, or burying ``foam.cover`` of the
    objects (whose top seen from above, objects alone, is then rendered on the finer height grid
    and max-pooled onto this one, so a thin object is not missed)."""
    if foam.cover is None:
        return profile(foam, xs, ys)
    hxs, hys = grid(foam.region, HEIGHT_STEP)
    above = height_map(view, foam.region, from_above=True, objects_only=True)
    pooled = ndimage.maximum_filter(np.clip(above - foam.floor, 0.0, None),
                                    size=int(np.ceil((xs[1] - xs[0]) / HEIGHT_STEP)))
    X, Y = np.meshgrid(xs, ys)
    tops = sample_grid(pooled, hxs, hys, np.c_[X.ravel(), Y.ravel()], 0).reshape(X.shape)
    return burying_profile(foam, xs, ys, tops)


def _sites(foam: Foam, rng: np.random.Generator) -> np.ndarray:
    """(N, 2) sphere sites no closer than the largest diameter: hexagonal grains of random
    orientation (one per Voronoi cell of ``GRAIN_SIZE``-spaced seeds, as poured beads pack),
    with the sites that crowd a neighbour grain's removed."""
    x0, y0, x1, y1 = foam.region
    s = 2 * foam.radius_max
    n = int(np.ceil(np.hypot(x1 - x0, y1 - y0) / 2 / s)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    unit = np.c_[(i + 0.5 * (j % 2)).ravel() * s, j.ravel() * s * np.sqrt(3) / 2]
    seeds = rng.uniform([x0, y0], [x1, y1], (max(1, int(round((x1 - x0) * (y1 - y0) / GRAIN_SIZE ** 2))), 2))
    parts, owner = [], cKDTree(seeds)
    for g in range(len(seeds)):
        a = rng.uniform(0, np.pi)
        pts = (unit + rng.uniform(0, s, 2)) @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
        pts += [(x0 + x1) / 2, (y0 + y1) / 2]
        pts = pts[(pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)]
        parts.append(pts[owner.query(pts)[1] == g])
    pts = np.concatenate(parts)
    drop = np.zeros(len(pts), dtype=bool)
    for a, b in sorted(cKDTree(pts).query_pairs(s * (1 - 1e-9))):
        if not drop[a]:
            drop[b] = True
    return pts[~drop]


def _filler(foam: Foam, F: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh 1.5 radii under the surface wherever the foam is at least two radii deep.

    It runs through objects that stick out of the foam, where they hide it."""
    X, Y = np.meshgrid(xs, ys)
    r = foam.radius_max
    verts = np.c_[X.ravel(), Y.ravel(), (foam.floor + F - 1.5 * r).ravel()]
    ny, nx = F.shape
    i, j = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    a = (i * nx + j).ravel()
    quads = np.stack([a, a + 1, a + nx + 1, a + nx], axis=1)
    quads = quads[(F.ravel() >= 2 * r)[quads].all(axis=1)]
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    used, faces = np.unique(faces, return_inverse=True)
    return verts[used], faces.reshape(-1, 3).astype(np.int64)


def place_foam(foam: Foam, world: World) -> None:
    """Fill ``foam.spheres`` and ``foam.filler`` for the settled physics ``world`` (fast method):
    the foam is part of the scene description that every renderer then draws."""
    if foam.depth <= 0:
        foam.spheres, foam.filler = np.zeros((0, 4)), None
        return
    rng = np.random.default_rng([foam.seed, 1])
    hxs, hys = grid(foam.region, HEIGHT_STEP)
    view = view_of(world)
    top, bottom = height_maps(view, foam.region)
    xs, ys = grid(foam.region, PROFILE_STEP)
    F = surface_profile(foam, view, xs, ys)
    sites = _sites(foam, rng)
    n = len(sites)
    radius = rng.uniform(foam.radius_min, foam.radius_max, n)
    angle, reach = rng.uniform(0, 2 * np.pi, n), (foam.radius_max - radius) * np.sqrt(rng.random(n))
    sites = sites + np.c_[np.cos(angle), np.sin(angle)] * reach[:, None]
    surface = foam.floor + sample_grid(F, xs, ys, sites, 1)
    cross = ndimage.generate_binary_structure(2, 1)
    below = sample_grid(top, hxs, hys, sites, 0)
    beside = sample_grid(ndimage.maximum_filter(top, footprint=cross), hxs, hys, sites, 0) + NEIGHBOUR_LIFT * radius
    roof = sample_grid(ndimage.minimum_filter(bottom, footprint=cross), hxs, hys, sites, 0)
    z = np.maximum(surface - radius * (1 + rng.uniform(-0.4, 0.4, n)), below + radius)
    thin = rng.uniform(0, 2, n) * radius
    on_top = (surface - below > thin) & (beside <= z + 0.5 * radius)
    low = np.maximum(surface - radius * (1 + rng.uniform(-0.4, 0.4, n)), foam.floor + radius)
    under = ~on_top & (surface - foam.floor > thin) & (low + radius <= roof)
    z = np.where(on_top, np.maximum(z, beside), low)
    keep = on_top | under
    foam.spheres = np.c_[sites, z, radius][keep]
    foam.filler = _filler(foam, F, xs, ys)
