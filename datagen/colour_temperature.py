"""The colour of a light of a given correlated colour temperature, for the scene's lights.

:func:`kelvin_to_rgb` takes a temperature in kelvin (``MIN_KELVIN`` .. ``MAX_KELVIN``) to the
chromaticity of a black body of that temperature on the Planckian locus (CIE 1931 xy, the cubic
fit of Kim et al., 2002, US patent 7024034), then to linear sRGB (D65) of that chromaticity,
scaled so that its largest component is 1: a light's colour in the convention of
:class:`datagen.scene.Light` (white = 1). A 2700 K lamp is reddish-orange, 6500 K daylight
close to white, higher temperatures bluish. :func:`draw_kelvin` draws temperatures uniformly in
mireds (1e6 / K), in which equal steps look like equal changes of colour.
"""
from __future__ import annotations

import numpy as np

from datagen.colour_names import SRGB_TO_XYZ

MIN_KELVIN, MAX_KELVIN = 1667.0, 25000.0  # the range of the Planckian-locus fit


def planckian_xy(kelvin: float) -> tuple[float, float]:
    """CIE 1931 (x, y) of a black body at ``kelvin`` (``MIN_KELVIN`` .. ``MAX_KELVIN``)."""
    t = float(np.clip(kelvin, MIN_KELVIN, MAX_KELVIN))
    if t <= 4000.0:
        x = -0.2661239e9 / t ** 3 - 0.2343589e6 / t ** 2 + 0.8776956e3 / t + 0.179910
    else:
        x = -3.0258469e9 / t ** 3 + 2.1070379e6 / t ** 2 + 0.2226347e3 / t + 0.240390
    if t <= 2222.0:
        y = -1.1063814 * x ** 3 - 1.34811020 * x ** 2 + 2.18555832 * x - 0.20219683
    elif t <= 4000.0:
        y = -0.9549476 * x ** 3 - 1.37418593 * x ** 2 + 2.09137015 * x - 0.16748867
    else:
        y = 3.0817580 * x ** 3 - 5.87338670 * x ** 2 + 3.75112997 * x - 0.37001483
    return x, y


def kelvin_to_rgb(kelvin: float) -> list[float]:
    """Linear sRGB colour (largest component 1) of a light of colour temperature ``kelvin``."""
    x, y = planckian_xy(kelvin)
    xyz = np.array([x / y, 1.0, (1.0 - x - y) / y])
    rgb = np.clip(np.linalg.solve(SRGB_TO_XYZ, xyz), 0.0, None)
    return [float(c) for c in rgb / rgb.max()]


def draw_kelvin(rng: np.random.Generator, kelvin: tuple[float, float]) -> float:
    """A colour temperature (K) in the range ``kelvin`` (low, high), uniform in mireds."""
    return float(1e6 / rng.uniform(1e6 / kelvin[1], 1e6 / kelvin[0]))
