"""Basic colour names of colours and of an object's pixels (numpy only): what a text target such
as "blue bowl" calls a colour, and what the generator records as an object's ``color_name``.

Palette (``PALETTE``): the eleven basic colour terms of English (Berlin & Kay): black, white,
gray, red, orange, yellow, green, blue, purple, pink, brown, each with one or more sRGB
prototypes (0..1), picked by hand near the term's focal colour (red 0.8, 0.08, 0.08; brown 0.5,
0.3, 0.1; ...) and, where one point cannot cover a term's range, at its light or dark end (light
and dark gray, sky blue, cyan and navy for blue, lime and teal for green, lavender, hot pink, tan).
A colour's name is the term of the prototype nearest to it in CIELAB (Euclidean, CIE76), a
space made so that equal distances look about equally different.

Conversion (:func:`srgb_to_lab`): sRGB components (floats 0..1, or integers 0..255) are
linearised with the IEC 61966-2-1 curve, taken to CIE XYZ with the sRGB (D65) matrix and to
L*a*b* against the D65 white (Xn, Yn, Zn) = (0.95047, 1, 1.08883), so sRGB white is L* = 100,
a* = b* = 0. A renderer's RGBA colour of an object (PyBullet writes it to 8-bit pixels as is;
Blender reads it as sRGB) is an sRGB colour.

Pixels (:func:`pixels_colour_name`): an image's exposure, and shading, change an object's pixels
from its colour. First the pixels' linear light is scaled by the image's exposure gain, which
brings its bright reference (the ``WHITE_PERCENTILE`` percentile of the pixels' largest
component, in linear light: foam, a white support, a highlight) to full scale (a white-patch
exposure correction; one gain for all three components, since per-component gains measured
worse). Shading then mostly darkens an object below its colour (the side away from the sun, its
own and other objects' cast shadows), apart from a few highlights, so the name is of the
per-channel median in Lab of the brightest pixels: those left after dropping the darkest
``DARK_TAIL`` and the brightest ``BRIGHT_TAIL`` of them by lightness.

Measured agreement of the pixel name of an instance's visible pixels with its recorded name,
on scenes of the paper and pybullet classes (random foam and daylight, 320 x 240):

- PyBullet renderer, 603 instances of 72 images (24 scenes, 3 views): 92.5 % (91.1 % of the
  recoloured objects, 99.1 % of the assets with their own colours); without the exposure gain
  90.2 %; the median of all the pixels 89.7 % (82.3 % without the gain); a dark share from 0.2
  to 0.8 gives 90.7 to 92.5 %.
- Blender (Cycles, 16 samples), 202 instances of 28 images (14 scenes, 2 views): 68.3 % (its
  images are darker and vary more in exposure: 50.0 % without the gain).

The misses are colours near a boundary between two terms that the light's tint, the exposure and
the clipping of bright pixels push across it (blue / purple, blue / gray, red / pink, green /
gray).
"""
from __future__ import annotations

import numpy as np

PALETTE: dict[str, tuple[tuple[float, float, float], ...]] = {
    "black": ((0.0, 0.0, 0.0),),
    "white": ((1.0, 1.0, 1.0),),
    "gray": ((0.5, 0.5, 0.5), (0.3, 0.3, 0.3), (0.72, 0.72, 0.72)),
    "red": ((0.8, 0.08, 0.08),),
    "orange": ((1.0, 0.55, 0.0),),
    "yellow": ((1.0, 0.92, 0.1), (0.95, 0.92, 0.55)),
    "green": ((0.15, 0.65, 0.15), (0.6, 0.85, 0.2), (0.55, 0.85, 0.6), (0.05, 0.6, 0.45)),
    "blue": ((0.1, 0.25, 0.85), (0.35, 0.65, 1.0), (0.1, 0.65, 0.85), (0.6, 0.8, 0.95), (0.05, 0.1, 0.45)),
    "purple": ((0.5, 0.15, 0.6), (0.7, 0.5, 0.9)),
    "pink": ((1.0, 0.6, 0.75), (0.95, 0.3, 0.65)),
    "brown": ((0.5, 0.3, 0.1), (0.7, 0.5, 0.3)),
}
NAMES = tuple(PALETTE)
DARK_TAIL = 0.6
BRIGHT_TAIL = 0.05
WHITE_PERCENTILE = 99.0
D65_WHITE = np.array([0.95047, 1.0, 1.08883])
SRGB_TO_XYZ = np.array([[0.4124564, 0.3575761, 0.1804375],
                        [0.2126729, 0.7151522, 0.0721750],
                        [0.0193339, 0.1191920, 0.9503041]])


def as_srgb(rgb) -> np.ndarray:
    """``rgb`` (..., 3 or 4; alpha dropped) as float sRGB 0..1: integer arrays are read as 0..255."""
    values = np.asarray(rgb)
    if values.shape[-1:] not in ((3,), (4,)):
        raise ValueError(f"a colour has 3 (RGB) or 4 (RGBA) components, got shape {values.shape}")
    values = values[..., :3]
    if np.issubdtype(values.dtype, np.integer):
        return values.astype(np.float64) / 255.0
    return np.clip(values.astype(np.float64), 0.0, 1.0)


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Linear light of sRGB components ``c`` (0..1), the IEC 61966-2-1 curve."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """sRGB components (0..1) of linear light ``linear`` (clipped to 0..1)."""
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def srgb_to_lab(rgb) -> np.ndarray:
    """CIELAB (D65) of sRGB colours ``rgb`` (..., 3): (..., 3) L* (0..100), a*, b*."""
    t = (srgb_to_linear(as_srgb(rgb)) @ SRGB_TO_XYZ.T) / D65_WHITE
    eps = (6 / 29) ** 3
    f = np.where(t > eps, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], axis=-1)


PROTOTYPE_NAMES = np.array([name for name, prototypes in PALETTE.items() for _ in prototypes])
PROTOTYPES_LAB = srgb_to_lab(np.array([p for prototypes in PALETTE.values() for p in prototypes]))


def lab_names(lab: np.ndarray) -> np.ndarray:
    """The palette name nearest (CIE76) to each Lab colour of ``lab`` (..., 3), as a str array."""
    lab = np.asarray(lab, dtype=np.float64)
    distance = np.linalg.norm(lab[..., None, :] - PROTOTYPES_LAB, axis=-1)
    return PROTOTYPE_NAMES[np.argmin(distance, axis=-1)]


def colour_name(rgb) -> str:
    """The basic colour name of one sRGB colour (3 or 4 components; floats 0..1, integers 0..255)."""
    values = np.asarray(rgb)
    if values.shape not in ((3,), (4,)):
        raise ValueError(f"one colour has 3 (RGB) or 4 (RGBA) components, got shape {values.shape}")
    return str(lab_names(srgb_to_lab(values)))


def exposure_gain(image: np.ndarray) -> float:
    """The factor on linear light that brings ``image``'s (H, W, 3) bright reference, the
    ``WHITE_PERCENTILE`` percentile of its pixels' largest component, to full scale (1 when
    the image is black)."""
    brightest = srgb_to_linear(as_srgb(image)).max(axis=-1)
    reference = float(np.percentile(brightest, WHITE_PERCENTILE)) if brightest.size else 0.0
    return 1.0 / reference if reference > 1e-3 else 1.0


def pixels_lab(image: np.ndarray, mask: np.ndarray, gain: float | None = None) -> np.ndarray | None:
    """The robust Lab colour of ``image``'s (H, W, 3) pixels under ``mask`` (H, W) bool, their
    linear light times ``gain`` (default: :func:`exposure_gain` of the image): the median after
    dropping the shading tails (module docstring); None when the mask is empty."""
    pixels = as_srgb(np.asarray(image)[np.asarray(mask, dtype=bool)])
    if not len(pixels):
        return None
    gain = exposure_gain(image) if gain is None else gain
    lab = srgb_to_lab(pixels if gain == 1.0 else linear_to_srgb(srgb_to_linear(pixels) * gain))
    lo, hi = np.quantile(lab[:, 0], [DARK_TAIL, 1.0 - BRIGHT_TAIL])
    kept = lab[(lab[:, 0] >= lo) & (lab[:, 0] <= hi)]
    return np.median(kept if len(kept) else lab, axis=0)


def pixels_colour_name(image: np.ndarray, mask: np.ndarray, gain: float | None = None) -> str | None:
    """The colour name of an object from its pixels ``mask`` (H, W) bool in ``image`` (H, W, 3)
    uint8 (a rendered or camera image), exposed by ``gain`` (default: the image's own,
    :func:`exposure_gain`; 1 for an image drawn at its true colours); None when the mask is empty."""
    lab = pixels_lab(image, mask, gain)
    return None if lab is None else str(lab_names(lab))
