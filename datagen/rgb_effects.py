"""A colour camera's effects on a rendered image: lens, sensor, image processing and compression.

:func:`draw_effects` draws one image's effects from a seeded generator as a JSON-able dict, which
``meta["rgb_effects"]`` records; :func:`apply_effects` applies them to the rendered RGB ((H, W, 3)
uint8 sRGB in, the same out), deterministically: the sensor noise comes from the dict's ``seed``.
With probability ``CLEAN`` an image gets no effect at all; otherwise each effect is on with its
own probability (``ON``) and its entry is None when off.

Applied in this order, in linear light (the sRGB curve of :mod:`datagen.colour_names` undone on
the way in, redone on the way out):

1. ``exposure``: gain of ``2 ** exposure`` (exposure in stops, ``EXPOSURE``), an exposure the
   camera's auto-exposure got a little wrong;
2. ``vignette``: light fall-off towards the corners, gain ``1 - vignette * (r / r_corner) ** 2``
   with ``r`` a pixel's distance from the image centre (``VIGNETTE``); then clipped to the
   sensor's full scale, 1;
3. ``noise``: ``{"full_well": n, "read": s}``: shot noise of a sensor that collects ``n``
   photo-electrons at full scale (``FULL_WELL``, drawn log-uniform) plus read noise of rms ``s``
   in linear units (``READ_NOISE``): Gaussian of variance ``x / n + s ** 2`` at linear value
   ``x``, independent per pixel and channel, then clipped to 0..1;
4. ``blur``: Gaussian blur of ``blur`` px standard deviation at ``REFERENCE_WIDTH`` columns
   (``BLUR``), scaled to the image's width (a 320-px image of the same camera is half as blurred
   in pixels); lens and demosaicing, which also make the noise spatially correlated, as in a
   real colour camera;
5. ``auto_white_balance``: a grey-world white balance of strength ``a`` (``AUTO_WHITE_BALANCE``):
   channel ``c`` gains ``(mean_green / mean_c) ** a``, the means over the image (after the steps
   above), which takes out part of a coloured light's cast (and, as a real camera's does, some
   of a strongly coloured scene's own colour);
6. ``white_balance``: per-channel gains ``[r, 1, b]`` (``WHITE_BALANCE``: the range of log ``r``
   and ``b``), the white balance's error; then clipped to 0..1;
7. ``gamma``: a tone curve ``x ** gamma`` (``GAMMA``) before the sRGB curve, then rounding to
   8 bits;
8. ``jpeg_quality``: a JPEG round trip at that quality (``JPEG_QUALITY``, OpenCV's libjpeg).

The ranges are tuned by eye against frames of a Kinect-type camera: slightly soft, little
visible noise (8-bit rms 1-2 in flat areas, more in blue), a mild colour cast.
"""
from __future__ import annotations

import cv2
import numpy as np

from datagen.colour_names import linear_to_srgb, srgb_to_linear

CLEAN = 0.1
ON = {"exposure": 0.7, "vignette": 0.4, "noise": 0.9, "blur": 0.8, "auto_white_balance": 0.8, "white_balance": 0.7,
      "gamma": 0.4, "jpeg_quality": 0.6}
EXPOSURE = (-0.3, 0.6)  # stops
VIGNETTE = (0.05, 0.3)
FULL_WELL = (1000.0, 10000.0)  # photo-electrons per pixel at full scale
READ_NOISE = (0.0005, 0.002)  # linear units
BLUR = (0.4, 1.2)  # px at REFERENCE_WIDTH
REFERENCE_WIDTH = 640
AUTO_WHITE_BALANCE = (0.2, 0.6)
WHITE_BALANCE = (-0.08, 0.08)  # natural log of the red and blue gains
GAMMA = (0.85, 1.15)
JPEG_QUALITY = (70, 98)
_LINEAR = srgb_to_linear(np.arange(256) / 255.0).astype(np.float32)  # uint8 sRGB -> linear


def draw_effects(rng: np.random.Generator) -> dict:
    """One image's effects (see the module docstring): every parameter, None for an effect that is off."""
    values = {"exposure": float(rng.uniform(*EXPOSURE)), "vignette": float(rng.uniform(*VIGNETTE)),
              "noise": {"full_well": float(np.exp(rng.uniform(*np.log(FULL_WELL)))),
                        "read": float(rng.uniform(*READ_NOISE))},
              "blur": float(rng.uniform(*BLUR)), "auto_white_balance": float(rng.uniform(*AUTO_WHITE_BALANCE)),
              "white_balance": [float(np.exp(rng.uniform(*WHITE_BALANCE))), 1.0,
                                float(np.exp(rng.uniform(*WHITE_BALANCE)))],
              "gamma": float(rng.uniform(*GAMMA)),
              "jpeg_quality": int(rng.integers(JPEG_QUALITY[0], JPEG_QUALITY[1] + 1))}
    clean = rng.random() < CLEAN
    on = {name: rng.random() < p for name, p in ON.items()}
    return {"seed": int(rng.integers(2 ** 31)),
            **{name: value if on[name] and not clean else None for name, value in values.items()}}


def _vignette(height: int, width: int, strength: float) -> np.ndarray:
    """(H, W, 1) float32 gain ``1 - strength * (r / r_corner) ** 2``."""
    y, x = np.mgrid[:height, :width].astype(np.float32)
    cy, cx = (height - 1) / 2, (width - 1) / 2
    r2 = ((x - cx) ** 2 + (y - cy) ** 2) / (cx ** 2 + cy ** 2)
    return (1.0 - strength * r2)[..., None]


def jpeg_round_trip(rgb: np.ndarray, quality: int) -> np.ndarray:
    """(H, W, 3) uint8 RGB encoded as JPEG at ``quality`` (0..100) and decoded again."""
    ok, data = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return np.ascontiguousarray(cv2.imdecode(data, cv2.IMREAD_COLOR)[..., ::-1])


def apply_effects(rgb: np.ndarray, params: dict | None) -> np.ndarray:
    """``rgb`` (H, W, 3) uint8 with the effects ``params`` of :func:`draw_effects` (module docstring);
    None (effects off, or a sample made before them) gives ``rgb`` as it is."""
    if params is None:
        return rgb
    x = _LINEAR[rgb]
    if params["exposure"] is not None:
        x = x * np.float32(2.0 ** params["exposure"])
    if params["vignette"] is not None:
        x = x * _vignette(*rgb.shape[:2], params["vignette"])
    x = np.minimum(x, 1.0)
    if params["noise"] is not None:
        noise = params["noise"]
        sigma = np.sqrt(x / noise["full_well"] + noise["read"] ** 2)
        x = np.clip(x + sigma * np.random.default_rng(params["seed"]).standard_normal(x.shape, dtype=np.float32),
                    0.0, 1.0)
    if params["blur"] is not None:
        x = cv2.GaussianBlur(x, (0, 0), params["blur"] * rgb.shape[1] / REFERENCE_WIDTH, borderType=cv2.BORDER_REFLECT)
    if params["auto_white_balance"] is not None:
        means = x.reshape(-1, 3).mean(axis=0)
        x = x * ((means[1] / np.maximum(means, 1e-6)) ** params["auto_white_balance"]).astype(np.float32)
    if params["white_balance"] is not None:
        x = x * np.asarray(params["white_balance"], dtype=np.float32)
    x = np.clip(x, 0.0, 1.0)
    if params["gamma"] is not None:
        x = x ** np.float32(params["gamma"])
    out = np.round(linear_to_srgb(x) * 255.0).astype(np.uint8)
    return out if params["jpeg_quality"] is None else jpeg_round_trip(out, params["jpeg_quality"])
