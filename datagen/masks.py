"""Amodal masks: each object's silhouette as if it were alone in the scene, on the image's grid.

Each object is drawn alone (the renderer hides all other bodies) inside the window where its
projected bounding box falls, so the cost is that of the object's own pixels; a silhouette that
touches its window's edge inside the image is drawn again over the full image. The masks are
those of drawing each object alone over the full image; for an object that nothing occludes the
amodal mask equals the visible one. Masks are (N, H, W) bool in the order of ``indices``.
"""
from __future__ import annotations

import numpy as np

from datagen.cameras import project
from datagen.render.base import Silhouettes, Window
from datagen.scene import Camera

PAD = 2


def object_window(renderer: Silhouettes, camera: Camera, index: int) -> Window | None:
    """The window holding object ``index``'s projection; None when it is out of view."""
    lo, hi = renderer.bounds(index)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    uv, z = project(camera, corners)
    if (z <= camera.near).any():
        return Window.full(camera)
    x0, y0 = np.floor(uv.min(axis=0)).astype(int) - PAD
    x1, y1 = np.ceil(uv.max(axis=0)).astype(int) + PAD + 1
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, camera.width), min(y1, camera.height)
    if x0 >= x1 or y0 >= y1:
        return None
    return Window(int(x0), int(y0), int(x1), int(y1))


def _touches_inner_edge(mask: np.ndarray, window: Window, camera: Camera) -> bool:
    return bool((window.x0 > 0 and mask[:, 0].any()) or (window.y0 > 0 and mask[0].any())
                or (window.x1 < camera.width and mask[:, -1].any())
                or (window.y1 < camera.height and mask[-1].any()))


def amodal_masks(renderer: Silhouettes, camera: Camera, indices: list[int]) -> np.ndarray:
    """(N, H, W) bool amodal masks of the objects ``indices``, each drawn in its own window."""
    masks = np.zeros((len(indices), camera.height, camera.width), dtype=bool)
    for n, index in enumerate(indices):
        window = object_window(renderer, camera, index)
        if window is None:
            continue
        sil = renderer.silhouette(camera, index, window)
        if window != Window.full(camera) and _touches_inner_edge(sil, window, camera):
            window = Window.full(camera)
            sil = renderer.silhouette(camera, index, window)
        masks[n, window.y0:window.y1, window.x0:window.x1] = sil
    return masks
