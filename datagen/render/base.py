"""The renderer interfaces: a settled scene description and a camera in, images out.

A backend (:mod:`datagen.render.pybullet_render`, :mod:`datagen.render.blender_render`, or any
registered in :data:`datagen.render.registry.RENDERERS`) is made from the settled scene and
implements :class:`Renderer`:

- ``render(camera, light) -> Frame``: the whole scene. ``Frame.rgb`` (H, W, 3) uint8,
  ``Frame.depth`` (H, W) float32 metres along the optical axis (0 where nothing was hit), and
  ``Frame.labels`` (H, W) int32 from the renderer's own segmentation: k + 1 where scene object k
  is visible, 0 for everything else (support, foam, background).

Amodal masks come from a :class:`Silhouettes` (the PyBullet renderer is one):

- ``silhouette(camera, k, window) -> (h, w) bool``: the pixels of ``window`` that object k
  covers when drawn with nothing else in the scene (its amodal mask), on the same pixel grid.
- ``bounds(k) -> (2, 3)``: a world box that contains object k, to choose the window.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from datagen.scene import Camera, Light


@dataclass
class Frame:
    """One rendered view; see the module docstring for shapes, dtypes and units."""

    rgb: np.ndarray
    depth: np.ndarray
    labels: np.ndarray


@dataclass(frozen=True)
class Window:
    """A pixel rectangle ``[x0, x1) x [y0, y1)`` of an image."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def width(self) -> int:
        """Number of columns."""
        return self.x1 - self.x0

    @property
    def height(self) -> int:
        """Number of rows."""
        return self.y1 - self.y0

    @classmethod
    def full(cls, camera: Camera) -> Window:
        """The whole image of ``camera``."""
        return cls(0, 0, camera.width, camera.height)


class Renderer(Protocol):
    """What the generator needs from a rendering backend (see the module docstring)."""

    def render(self, camera: Camera, light: Light) -> Frame:
        """Draw the whole scene."""


class Silhouettes(Protocol):
    """What the amodal masks are drawn with (see the module docstring)."""

    def silhouette(self, camera: Camera, index: int, window: Window) -> np.ndarray:
        """Object ``index`` drawn alone, cropped to ``window``."""

    def bounds(self, index: int) -> np.ndarray:
        """(2, 3) world min/max corners containing object ``index``."""
