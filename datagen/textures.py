"""Procedural surface textures for the table plane and the room around it, cached as 512x512
RGB PNG files.

A texture is named ``<kind>/<variant>`` (``VARIANTS`` variants of each kind); the name alone
fixes the image, so provenance needs only the name. :data:`KINDS` are the plane's (wood, marble,
checker, speckle; :func:`random_texture` draws from them); :data:`ROOM_KINDS` are the surfaces of
rooms (:mod:`datagen.room`): straight wooden ``planks``, herringbone ``parquet``, a table's
``laminate`` sheet, ``paint`` on a wall or a melamine top, ``carpet``, ``tiles`` with grout lines
and ``concrete``. Every image tiles seamlessly and spans :func:`texture_span` metres on a
surface (UVs in metres / span): planks are 8-20 cm wide, tiles 20-60 cm. The room kinds' images
carry a wood tone or a nearly neutral grey whose hue the surface's colour gives. Files live in
``<cache>/textures/<TEXTURE_VERSION>/<kind>_<variant>.png``; bump the version whenever the
images of existing names change, so that stale cached files are never used.
"""
from __future__ import annotations

import colorsys
import hashlib
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from manifests import atomic
from manifests.errors import InputError

KINDS = ("wood", "marble", "checker", "speckle")
ROOM_KINDS = ("planks", "parquet", "laminate", "paint", "carpet", "tiles", "concrete")
VARIANTS = 16
SIZE = 512
TEXTURE_VERSION = "v2"
PLANE_SPAN = 0.75  # m one image of the plane's kinds spans (the 3 m plane shows it 4 times across)
SPAN = {"planks": 1.2, "parquet": 1.6, "laminate": 1.0, "paint": 1.0, "carpet": 0.5, "tiles": 1.2,
        "concrete": 1.5}  # m one image of a room kind spans


def _smooth_noise(rng: np.random.Generator, cells: int, rows: int | None = None) -> np.ndarray:
    """(SIZE, SIZE) value noise in 0..1 with about ``cells`` features across and ``rows`` (default
    ``cells``) down (wraps around); few cells across and many down make streaks along x."""
    grid = rng.random((cells if rows is None else rows, cells)).astype(np.float32)
    tiled = np.tile(grid, (3, 3))
    big = cv2.resize(tiled, (3 * SIZE, 3 * SIZE), interpolation=cv2.INTER_CUBIC)
    return np.clip(big[SIZE:2 * SIZE, SIZE:2 * SIZE], 0, 1)


def _hsv(h: float, s: float, v: float) -> np.ndarray:
    """(3,) RGB 0..1 of a hue, saturation and value."""
    return np.array(colorsys.hsv_to_rgb(h, s, v))


def _grain(rng: np.random.Generator) -> np.ndarray:
    """(SIZE, SIZE) wood grain in 0..1 running along x: growth rings warped by slow noise over
    long fine streaks (wraps around)."""
    y = np.arange(SIZE)[:, None] / SIZE
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (int(rng.integers(20, 60)) * y + 2.0 * _smooth_noise(rng, 3, 8)))
    return 0.55 * rings ** 2 + 0.45 * _smooth_noise(rng, 4, 128)


def _boards(rng: np.random.Generator, keys: np.ndarray, along: np.ndarray, across: np.ndarray) -> np.ndarray:
    """(SIZE, SIZE, 3) wooden boards, birch to walnut: pixel (i, j) lies ``along`` and ``across``
    px into board ``keys[i, j]``; each board shows the grain from its own offset in its own
    shade, with dark gaps along its sides and ends."""
    tone = _hsv(rng.uniform(0.06, 0.11), rng.uniform(0.2, 0.5), rng.uniform(0.4, 0.95))
    contrast = rng.uniform(0.12, 0.3)
    grain = _grain(rng)
    boards, index = np.unique(keys, return_inverse=True)
    index = index.reshape(keys.shape)
    offset = rng.integers(0, SIZE, (len(boards), 2))
    shade = 1 + rng.normal(0, 0.07, len(boards))
    g = grain[(across.astype(int) + offset[index, 0]) % SIZE, (along.astype(int) + offset[index, 1]) % SIZE]
    gap = (across < 1) | (along < 1)
    return tone * (shade[index] * (1 - contrast * g) * np.where(gap, 0.55, 1.0))[..., None]


def _planks(rng: np.random.Generator) -> np.ndarray:
    """Straight boards along x, 6-15 across the image (8-20 cm wide), one or two per row along
    it, their joints staggered from row to row."""
    rows, per_row = int(rng.integers(6, 16)), int(rng.integers(1, 3))
    iy, ix = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    width, length = SIZE / rows, SIZE / per_row
    row = np.floor(iy / width).astype(int)
    along = ix + rng.uniform(0, SIZE, rows)[row]
    keys = row * per_row + np.floor(along / length).astype(int) % per_row
    return _boards(rng, keys, along % length, iy - row * width)


def _parquet(rng: np.random.Generator) -> np.ndarray:
    """Herringbone parquet of blocks n = 3-5 times as long as wide (8-13 cm wide): horizontal
    blocks at the lattice a = (w, w), b = (L, -L), each with a vertical one at (L, w - L); the
    image spans two lattice periods (4 n block widths) each way, so it tiles."""
    n = int(rng.integers(3, 6))
    w = SIZE / (4 * n)
    L = n * w
    iy, ix = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    keys, along, across = np.full((SIZE, SIZE), -1), np.zeros((SIZE, SIZE)), np.zeros((SIZE, SIZE))
    for vertical, (dx, dy) in ((0, (0.0, 0.0)), (1, (L, w - L))):
        qx, qy = ix - dx, iy - dy
        s, t = np.floor((qx + qy) / (2 * w)), np.floor((qx - qy) / (2 * L))
        for di in range(int(np.ceil((n + 1) / 2)) + 1):
            for dk in (0, 1):
                i, k = s - di, t + dk
                u, v = qx - (i * w + k * L), qy - (i * w - k * L)
                long_side, short_side = (v, u) if vertical else (u, v)
                inside = (long_side >= 0) & (long_side < L) & (short_side >= 0) & (short_side < w) & (keys < 0)
                ox, oy = (i + k * n + vertical * n) % (4 * n), (i - k * n + vertical * (1 - n)) % (4 * n)
                keys[inside] = ((vertical * 4 * n + ox) * 4 * n + oy)[inside]
                along[inside], across[inside] = long_side[inside], short_side[inside]
    return _boards(rng, keys, along, across)


def _laminate(rng: np.random.Generator) -> np.ndarray:
    """A table top's laminate sheet: pale wood with a fine, faint grain along x, no joints."""
    tone = _hsv(rng.uniform(0.06, 0.1), rng.uniform(0.08, 0.3), rng.uniform(0.75, 0.97))
    t = 0.7 * _grain(rng) + 0.3 * _smooth_noise(rng, 3)
    return tone * (1 - rng.uniform(0.05, 0.14) * t)[..., None]


def _neutral(value: np.ndarray) -> np.ndarray:
    """(SIZE, SIZE, 3) grey image of ``value`` (SIZE, SIZE), for surfaces whose colour gives the hue."""
    return np.repeat(value[..., None], 3, axis=2)


def _paint(rng: np.random.Generator) -> np.ndarray:
    """Painted plaster: near white with a faint roller stipple and unevenness."""
    fine, broad = _smooth_noise(rng, 160) - 0.5, _smooth_noise(rng, 8) - 0.5
    return _neutral(rng.uniform(0.86, 0.97) * (1 + rng.uniform(0.02, 0.06) * fine + 0.04 * broad))


def _carpet(rng: np.random.Generator) -> np.ndarray:
    """Loop-pile carpet: pixel-scale pile (a 3x3 mean of random pixels, wrapped) over mottling."""
    pile = rng.random((SIZE, SIZE))
    pile = sum(np.roll(pile, (dy, dx), axis=(0, 1)) for dy in (-1, 0, 1) for dx in (-1, 0, 1)) / 9
    t = 0.6 * (pile - 0.5) / 0.1 + 0.4 * (_smooth_noise(rng, 24) - 0.5)
    return _neutral(rng.uniform(0.65, 0.9) * (1 + rng.uniform(0.08, 0.16) * t))


def _tiles(rng: np.random.Generator) -> np.ndarray:
    """Square tiles, 2-6 across the image (20-60 cm), 2-6 mm grout lines, each tile a little
    lighter or darker, glazed white to terracotta."""
    n = int(rng.integers(2, 7))
    grout = max(1.0, SIZE / SPAN["tiles"] * rng.uniform(0.002, 0.006))
    if rng.random() < 0.7:
        tone = _hsv(rng.uniform(0.0, 0.15), rng.uniform(0.0, 0.12), rng.uniform(0.75, 0.97))
    else:
        tone = _hsv(rng.uniform(0.0, 0.6), rng.uniform(0.2, 0.6), rng.uniform(0.4, 0.85))
    iy, ix = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    side = SIZE / n
    tile = np.floor(iy / side).astype(int) * n + np.floor(ix / side).astype(int)
    shade = 1 + rng.normal(0, 0.03, n * n)[tile] + 0.06 * (_smooth_noise(rng, 40) - 0.5)
    joint = (iy % side < grout) | (ix % side < grout)
    rgb = tone * shade[..., None]
    return np.where(joint[..., None], rng.uniform(0.45, 0.85), rgb)


def _concrete(rng: np.random.Generator) -> np.ndarray:
    """Cast concrete: grey mottling at three scales with scattered dark pores."""
    t = 0.5 * _smooth_noise(rng, 6) + 0.3 * _smooth_noise(rng, 24) + 0.2 * _smooth_noise(rng, 96) - 0.5
    pores = rng.random((SIZE, SIZE)) < 0.002
    value = rng.uniform(0.5, 0.75) * (1 + 0.3 * t) * np.where(pores, 0.6, 1.0)
    return _neutral(value) * (1 + rng.normal(0, 0.01, 3))


ROOM_IMAGES = {"planks": _planks, "parquet": _parquet, "laminate": _laminate, "paint": _paint, "carpet": _carpet,
               "tiles": _tiles, "concrete": _concrete}  # (SIZE, SIZE, 3) float 0..1 of a seeded Generator


def _image(kind: str, rng: np.random.Generator) -> np.ndarray:
    if kind in ROOM_KINDS:
        return np.clip(ROOM_IMAGES[kind](rng) * 255, 0, 255).astype(np.uint8)
    base = rng.uniform(0.25, 0.85, 3)
    other = np.clip(base * rng.uniform(0.5, 0.9) + rng.normal(0, 0.05, 3), 0, 1)
    y, x = np.mgrid[0:SIZE, 0:SIZE] / SIZE
    if kind == "wood":
        warp = _smooth_noise(rng, 6)
        t = 0.5 + 0.5 * np.sin(2 * np.pi * (int(rng.integers(10, 30)) * y + 3 * warp))
    elif kind == "marble":
        t = 0.5 + 0.5 * np.sin(2 * np.pi * (2 * x + 2.5 * _smooth_noise(rng, 5)))
    elif kind == "checker":
        n = int(rng.integers(4, 12))
        t = ((np.floor(x * n) + np.floor(y * n)) % 2) * 0.8 + 0.2 * _smooth_noise(rng, 32)
    elif kind == "speckle":
        t = 0.6 * _smooth_noise(rng, 16) + 0.4 * rng.random((SIZE, SIZE))
    else:
        raise InputError(f"texture kind {kind!r}: unknown (known: {', '.join(KINDS)})")
    rgb = base[None, None] * (1 - t[..., None]) + other[None, None] * t[..., None]
    return np.clip(rgb * 255, 0, 255).astype(np.uint8)


def texture_path(name: str, cache_dir: Path) -> Path:
    """The PNG of texture ``name`` (``wood/03``), generated on first use."""
    kind = _kind(name)
    path = Path(cache_dir) / "textures" / TEXTURE_VERSION / f"{kind}_{name.partition('/')[2]}.png"
    return cached_png(path, f"{TEXTURE_VERSION}/{name}", lambda rng: _image(kind, rng))


def cached_png(path: Path, key: str, draw: Callable[[np.random.Generator], np.ndarray]) -> Path:
    """``path``: an RGB PNG written (atomically) on first use from ``draw(rng)``, an (H, W, 3) uint8
    image, with ``rng`` seeded by the string ``key`` alone, so a key gives the same image anywhere."""
    if not path.exists():
        digest = hashlib.sha256(key.encode()).digest()
        rgb = draw(np.random.default_rng(int.from_bytes(digest[:8], "little")))
        _, png = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        atomic.write_bytes(path, png.tobytes())
    return path


def random_texture(rng: np.random.Generator) -> str:
    """A random texture name."""
    return f"{KINDS[int(rng.integers(len(KINDS)))]}/{int(rng.integers(VARIANTS)):02d}"


def _kind(name: str) -> str:
    """The kind of texture ``name``, or an InputError when it is no ``<kind>/<variant>``."""
    kind, _, variant = name.partition("/")
    if kind not in KINDS + ROOM_KINDS or not variant.isdigit():
        raise InputError(f"texture {name!r}: expected <kind>/<variant> with kind in {', '.join(KINDS + ROOM_KINDS)}")
    return kind


def texture_span(name: str) -> float:
    """Metres of surface one image of texture ``name`` covers (its UVs are metres / span)."""
    return SPAN.get(_kind(name), PLANE_SPAN)
