"""Procedural surface textures for the table plane, cached as 512x512 RGB PNG files.

A texture is named ``<kind>/<variant>`` (kinds in :data:`KINDS`, ``VARIANTS`` variants each);
the name alone fixes the image, so provenance needs only the name. Files live in
``<cache>/textures/<TEXTURE_VERSION>/<kind>_<variant>.png``; bump the version whenever
the images change, so that stale cached files are never used.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np

from manifests import atomic
from manifests.errors import InputError

KINDS = ("wood", "marble", "checker", "speckle")
VARIANTS = 16
SIZE = 512
TEXTURE_VERSION = "v2"


def _smooth_noise(rng: np.random.Generator, cells: int) -> np.ndarray:
    """(SIZE, SIZE) value noise in 0..1 with about ``cells`` features per side (wraps around)."""
    grid = rng.random((cells, cells)).astype(np.float32)
    tiled = np.tile(grid, (3, 3))
    big = cv2.resize(tiled, (3 * SIZE, 3 * SIZE), interpolation=cv2.INTER_CUBIC)
    return np.clip(big[SIZE:2 * SIZE, SIZE:2 * SIZE], 0, 1)


def _image(kind: str, rng: np.random.Generator) -> np.ndarray:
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
    kind, _, variant = name.partition("/")
    if kind not in KINDS or not variant.isdigit():
        raise InputError(f"texture {name!r}: expected <kind>/<variant> with kind in {', '.join(KINDS)}")
    path = Path(cache_dir) / "textures" / TEXTURE_VERSION / f"{kind}_{variant}.png"
    if not path.exists():
        digest = hashlib.sha256(f"{TEXTURE_VERSION}/{name}".encode()).digest()
        rgb = _image(kind, np.random.default_rng(int.from_bytes(digest[:8], "little")))
        _, png = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        atomic.write_bytes(path, png.tobytes())
    return path


def random_texture(rng: np.random.Generator) -> str:
    """A random texture name."""
    return f"{KINDS[int(rng.integers(len(KINDS)))]}/{int(rng.integers(VARIANTS)):02d}"
