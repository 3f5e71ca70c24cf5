"""Parametric meshes of the 14 object classes of the LAC-Net robot experiments.

``build(category, rng)`` returns the parts (:class:`datagen.meshes.Mesh`, metres) of one random
instance of the class, centred on its bounding-box centre. Dimensions are drawn from ranges
around real household objects; each part is convex or nearly so, because PyBullet gives every
part its own convex hull for collisions.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from datagen.meshes import Mesh, bounds, box, cylinder, prism, revolve, rotation, tube

ALONG_X = rotation("y", np.pi / 2)


def _centred(parts: list[Mesh]) -> list[Mesh]:
    centre = bounds(parts).mean(axis=0)
    return [p.transformed(translation=-centre) for p in parts]


def _split_tube(path: np.ndarray, radii: np.ndarray, pieces: int, segments: int = 16) -> list[Mesh]:
    cuts = np.linspace(0, len(path) - 1, pieces + 1).round().astype(int)
    return [tube(path[a:b + 1], radii[a:b + 1], segments) for a, b in zip(cuts[:-1], cuts[1:])]


def stick(rng: np.random.Generator) -> list[Mesh]:
    """A round or square wooden stick, 15-30 cm long."""
    length = rng.uniform(0.15, 0.30)
    if rng.random() < 0.3:
        side = rng.uniform(0.01, 0.02)
        return [box([length, side, side])]
    return [cylinder(rng.uniform(0.005, 0.012), length, 12).transformed(ALONG_X)]


def box_(rng: np.random.Generator) -> list[Mesh]:
    """A carton."""
    return [box([rng.uniform(0.05, 0.16), rng.uniform(0.04, 0.10), rng.uniform(0.02, 0.08)])]


def balloon(rng: np.random.Generator) -> list[Mesh]:
    """An inflated balloon: an egg shape with a knot."""
    radius, stretch = rng.uniform(0.045, 0.075), rng.uniform(1.1, 1.35)
    t = np.linspace(0, np.pi, 17)
    body = revolve(np.c_[radius * np.sin(t) * (1 - 0.12 * np.cos(t)), -stretch * radius * np.cos(t)])
    bottom = -stretch * radius
    knot = revolve([(0.0, bottom - 0.012), (0.006, bottom - 0.006), (0.003, bottom + 0.002)], 12,
                   cap_top=True)
    return _centred([body, knot])


def hammer(rng: np.random.Generator) -> list[Mesh]:
    """A claw-less hammer: round handle along x, square head across it at one end."""
    length, r = rng.uniform(0.22, 0.32), rng.uniform(0.010, 0.015)
    head = rng.uniform(0.025, 0.035)
    handle = cylinder(r, length, 16).transformed(ALONG_X)
    top = box([head, rng.uniform(0.08, 0.12), head]).transformed(translation=(length / 2 - head / 2, 0, 0))
    return _centred([handle, top])


def _vessel(r_bottom: float, r_top: float, height: float, wall: float) -> Mesh:
    return revolve([(0.0, 0.0), (r_bottom, 0.0), (r_top, height), (r_top - wall, height),
                    (r_bottom - wall, wall), (0.0, wall)], 28)


def cup(rng: np.random.Generator) -> list[Mesh]:
    """A tapered drinking cup, open at the top."""
    rb = rng.uniform(0.022, 0.032)
    return _centred([_vessel(rb, rb + rng.uniform(0.005, 0.015), rng.uniform(0.07, 0.11), 0.003)])


def banana(rng: np.random.Generator) -> list[Mesh]:
    """A banana: a tube of tapering section swept along a circular arc."""
    bend, span, thick = rng.uniform(0.10, 0.15), rng.uniform(1.2, 1.8), rng.uniform(0.014, 0.02)
    phi = np.linspace(-span / 2, span / 2, 17)
    path = np.c_[bend * np.sin(phi), bend * (1 - np.cos(phi)), np.zeros_like(phi)]
    s = np.linspace(0, 1, len(phi))
    radii = thick * (0.25 + 0.75 * np.sin(np.pi * s) ** 0.6)
    return _centred(_split_tube(path, radii, 4))


def bottle(rng: np.random.Generator) -> list[Mesh]:
    """A bottle with shoulder, neck and cap."""
    r, height = rng.uniform(0.028, 0.04), rng.uniform(0.15, 0.24)
    neck, shoulder = rng.uniform(0.011, 0.015), rng.uniform(0.03, 0.05)
    body_top = height - shoulder - rng.uniform(0.03, 0.05)
    t = np.linspace(0, np.pi / 2, 7)
    shoulder_curve = [(neck + (r - neck) * np.cos(a), body_top + shoulder * np.sin(a)) for a in t]
    body = revolve([(0.0, 0.0), (r, 0.0)] + shoulder_curve + [(neck, height)], 24, cap_top=True)
    cap = cylinder(neck + 0.002, 0.015, 20).transformed(translation=(0, 0, height))
    return _centred([body, cap])


def bowl(rng: np.random.Generator) -> list[Mesh]:
    """A round bowl on a foot ring."""
    r, depth, wall = rng.uniform(0.06, 0.09), rng.uniform(0.04, 0.065), 0.004
    foot = 0.45 * r
    s = np.linspace(0, 1, 9)
    outer = [(foot + (r - foot) * np.sin(a * np.pi / 2), depth * (1 - np.cos(a * np.pi / 2))) for a in s]
    inner = [(max(rr - wall, 0.0), z + wall) for rr, z in outer[::-1]]
    return _centred([revolve([(0.0, 0.0)] + outer + inner + [(0.0, wall)], 32)])


def mug(rng: np.random.Generator) -> list[Mesh]:
    """A straight mug with a C-shaped handle."""
    r, height = rng.uniform(0.035, 0.045), rng.uniform(0.08, 0.105)
    body = _vessel(r, r, height, 0.004)
    reach = rng.uniform(0.022, 0.03)
    phi = np.linspace(-np.pi / 2, np.pi / 2, 13)
    lift = height / 2 + 0.8 * (height / 2 - 0.012) * np.sin(phi)
    path = np.c_[r - 0.003 + reach * np.cos(phi), np.zeros_like(phi), lift]
    return _centred([body] + _split_tube(path, np.full(len(phi), 0.006), 3, 12))


def telephone(rng: np.random.Generator) -> list[Mesh]:
    """A telephone handset: an arched grip with ear- and mouthpiece cups."""
    grip, r = rng.uniform(0.12, 0.16), rng.uniform(0.011, 0.014)
    x = np.linspace(-grip / 2, grip / 2, 11)
    path = np.c_[x, np.zeros_like(x), 0.015 * (1 - (2 * x / grip) ** 2)]
    cups = [cylinder(rng.uniform(0.022, 0.028), 0.025, 24).transformed(translation=(sx * grip / 2, 0, -0.008))
            for sx in (-1, 1)]
    return _centred(_split_tube(path, np.full(len(x), r), 2) + cups)


def knife(rng: np.random.Generator) -> list[Mesh]:
    """A kitchen knife: box handle and a thin blade that narrows to its tip."""
    handle_len, blade_len, width = rng.uniform(0.09, 0.12), rng.uniform(0.10, 0.16), rng.uniform(0.018, 0.03)
    handle = box([handle_len, 0.02, 0.016]).transformed(translation=(-handle_len / 2, 0, 0))
    blade = prism([(0.0, -width / 2), (0.8 * blade_len, -width / 2), (blade_len, width / 2), (0.0, width / 2)],
                  0.0025)
    return _centred([handle, blade])


def mouse(rng: np.random.Generator) -> list[Mesh]:
    """A computer mouse: half an ellipsoid on a flat base."""
    t = np.linspace(np.pi / 2, 0, 9)
    dome = revolve(np.c_[np.sin(t), np.cos(t)], 24, cap_bottom=True, max_edge=np.inf)
    return _centred([dome.scaled([rng.uniform(0.05, 0.065), rng.uniform(0.03, 0.037), rng.uniform(0.025, 0.035)])])


def screwdriver(rng: np.random.Generator) -> list[Mesh]:
    """A screwdriver: fluted handle and a thin steel shaft along x."""
    handle_len, shaft_len = rng.uniform(0.08, 0.11), rng.uniform(0.07, 0.15)
    handle = cylinder(rng.uniform(0.011, 0.016), handle_len, 8).transformed(ALONG_X, (-handle_len / 2, 0, 0))
    shaft = cylinder(rng.uniform(0.0025, 0.0035), shaft_len, 10).transformed(ALONG_X, (shaft_len / 2, 0, 0))
    return _centred([handle, shaft])


def drill(rng: np.random.Generator) -> list[Mesh]:
    """A cordless drill: motor body, chuck, bit, pistol grip and battery."""
    r, length = rng.uniform(0.028, 0.035), rng.uniform(0.14, 0.19)
    body = cylinder(r, length, 20).transformed(ALONG_X)
    chuck = revolve([(0.016, 0.0), (0.012, 0.04)], 16, cap_bottom=True, cap_top=True)
    chuck = chuck.transformed(ALONG_X, (length / 2, 0, 0))
    bit = cylinder(0.003, 0.05, 8).transformed(ALONG_X, (length / 2 + 0.065, 0, 0))
    grip_h = rng.uniform(0.09, 0.12)
    grip = box([0.035, 0.03, grip_h]).transformed(rotation("y", -0.25), (-length / 4, 0, -r - grip_h / 2 + 0.01))
    battery = box([0.075, 0.06, 0.03]).transformed(translation=(-length / 4 - 0.02, 0, -r - grip_h))
    return _centred([body, chuck, bit, grip, battery])


BUILDERS: dict[str, Callable[[np.random.Generator], list[Mesh]]] = {
    "stick": stick, "box": box_, "balloon": balloon, "hammer": hammer, "cup": cup, "banana": banana,
    "bottle": bottle, "bowl": bowl, "mug": mug, "telephone": telephone, "knife": knife, "mouse": mouse,
    "screwdriver": screwdriver, "drill": drill,
}
CLASSES = tuple(BUILDERS)


def build(category: str, rng: np.random.Generator) -> list[Mesh]:
    """The parts of one random instance of ``category`` (one of :data:`CLASSES`)."""
    return BUILDERS[category](rng)
