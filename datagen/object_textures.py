"""Procedural print textures for generated objects: packaging, labels and patterned plastics,
cached as ``SIZE`` x ``SIZE`` RGB PNG files.

A texture is named ``<family>/<variant>`` (families in :data:`FAMILIES`, ``VARIANTS`` variants
each); the name alone fixes the image (:func:`datagen.textures.cached_png`), so provenance needs
only the name. Files live in ``<cache>/object_textures/<VERSION>/<family>_<variant>.png``; bump
the version whenever the images of existing names change.

- ``stripes``: bands of several colours and thin lines across the print, some of them slanted;
- ``blocks``: coloured panels with lines of lettering, like the faces of a carton;
- ``noise``: a mottled, marbled print of two or three colours;
- ``dots``: polka dots on a plain ground, some ringed;
- ``label``: a printed label: a coloured band with a brand name, smaller lettering, a logo-like
  badge (a disc, star or diamond with a letter) and sometimes a barcode;
- ``carton``: packaging in its own colours: a full-bleed ground ink, one to three large fields
  of other inks (bands, a slanted field, a panel, a disc) that cross the faces, a bold name, a
  badge and lettering.

Colour: the renderers multiply an object's texture by its colour (``SceneObject.color``; PyBullet's
``rgbaColor``, Blender's multiply node), so the image's white becomes the object's colour, its
greys darker shades of it, and its coloured inks that colour times the object's. Every image of
the ``PRINT_FAMILIES`` is mostly a near-white ground (at least ``GROUND_SHARE`` of its pixels,
and its brightest colour), so an object looks mostly its colour and keeps the colour name of its
colour (the median of its brightest pixels, :func:`datagen.colour_names.pixels_colour_name`). A
``carton`` print (:func:`own_colours`) is shown in its own colours instead: its object has no
colour (``color`` None) and is named from its albedo, its dominant ink
(:mod:`datagen.object_colours`). Real packaging is mostly such prints: large fields of several
colours whose edges cross a box's faces, which a segmenter must learn not to split objects at.
One image spans one UV tile, ``datagen.meshes.UV_TILE`` metres of surface, drawn upright (v up =
the image's top row).
"""
from __future__ import annotations

import colorsys
import string
from pathlib import Path

import cv2
import numpy as np

from datagen.textures import cached_png
from manifests.errors import InputError

PRINT_FAMILIES = ("stripes", "blocks", "noise", "dots", "label")  # multiplied by the object's colour
OWN_COLOURS = "carton"  # shown in its own colours
FAMILIES = (*PRINT_FAMILIES, OWN_COLOURS)
VARIANTS = 32
SIZE = 256
VERSION = "v1"
GROUND_SHARE = 0.45
FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_COMPLEX)
WHITE = (255, 255, 255)


def _rgb(color) -> tuple[int, int, int]:
    """An RGB colour 0..1 as the 0..255 integers OpenCV draws with."""
    return tuple(int(round(255 * float(c))) for c in color)


def _ink(rng: np.random.Generator) -> tuple[int, int, int]:
    """A printing colour: a strong hue most of the time, else a grey (a shade of the object)."""
    if rng.random() < 0.25:
        return _rgb([rng.uniform(0.45, 0.8)] * 3)
    return _rgb(colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.45, 1.0), rng.uniform(0.55, 1.0)))


def _dark(rng: np.random.Generator) -> tuple[int, int, int]:
    """A lettering colour: near-black, or a deep hue."""
    if rng.random() < 0.6:
        return _rgb([rng.uniform(0.03, 0.18)] * 3)
    return _rgb(colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.5, 1.0), rng.uniform(0.15, 0.4)))


def _ground(rng: np.random.Generator) -> np.ndarray:
    """(SIZE, SIZE, 3) uint8 a near-white ground, faintly uneven like printed board."""
    tone = 1.0 - rng.uniform(0.0, 0.03, 3)
    grain = rng.normal(0.0, 0.01, (SIZE, SIZE, 1))
    return np.clip((tone[None, None] + grain) * 255, 0, 255).astype(np.uint8)


def _word(rng: np.random.Generator, lo: int, hi: int) -> str:
    """Random capital letters (and now and then a digit), ``lo`` to ``hi`` long."""
    letters = string.ascii_uppercase * 3 + string.digits
    return "".join(letters[int(i)] for i in rng.integers(len(letters), size=int(rng.integers(lo, hi + 1))))


def _text(img: np.ndarray, rng: np.random.Generator, text: str, centre: tuple[float, float], height: float,
          color: tuple[int, int, int], bold: bool = False, width: float = SIZE) -> None:
    """Draw ``text`` centred at pixel ``centre``, about ``height`` px tall and at most ``width`` px
    wide (anti-aliased, in place)."""
    font = FONTS[int(rng.integers(len(FONTS)))]
    thickness = max(1, int(round(height / (8 if bold else 14))))
    (w, h), _ = cv2.getTextSize(text, font, 1.0, thickness)
    scale = min(height / max(h, 1), width / max(w, 1))
    (w, h), _ = cv2.getTextSize(text, font, scale, thickness)
    origin = (int(centre[0] - w / 2), int(centre[1] + h / 2))
    cv2.putText(img, text, origin, font, scale, color, thickness, cv2.LINE_AA)


def _text_lines(img: np.ndarray, rng: np.random.Generator, box: tuple[int, int, int, int],
                color: tuple[int, int, int], lines: int) -> None:
    """``lines`` lines of small lettering left-aligned in the pixel ``box`` (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = box
    pitch = (y1 - y0) / max(lines, 1)
    for k in range(lines):
        words = " ".join(_word(rng, 2, 6) for _ in range(int(rng.integers(1, 4))))
        font = FONTS[int(rng.integers(len(FONTS)))]
        height = pitch * rng.uniform(0.4, 0.65)
        (w, h), _ = cv2.getTextSize(words, font, 1.0, 1)
        scale = min(height / max(h, 1), (x1 - x0) / max(w, 1))
        y = int(y0 + (k + 0.5) * pitch + height / 2)
        cv2.putText(img, words, (x0, y), font, scale, color, 1, cv2.LINE_AA)


def _stripes(img: np.ndarray, rng: np.random.Generator) -> None:
    """2-5 bands (20-50 % of the print), some edged by a thin line, level or slanted so they tile."""
    y, x = np.mgrid[0:SIZE, 0:SIZE] / SIZE
    slant = 0 if rng.random() < 0.7 else int(rng.choice([-2, -1, 1, 2]))
    t = (y + slant * x) % 1.0
    share = rng.uniform(0.2, 0.5)
    widths = rng.dirichlet(np.ones(int(rng.integers(2, 6)))) * share
    gaps = rng.dirichlet(np.ones(len(widths))) * (1 - share)
    start = rng.random()
    for width, gap in zip(widths, gaps):
        band = ((t - start) % 1.0) < width
        img[band] = _ink(rng)
        if rng.random() < 0.4:
            edge = np.abs(((t - start) % 1.0) - width) < 0.006
            img[edge] = _dark(rng)
        start += width + gap


def _blocks(img: np.ndarray, rng: np.random.Generator) -> None:
    """1-3 coloured panels, a bold name and lines of small lettering."""
    for _ in range(int(rng.integers(1, 4))):
        w, h = (int(v) for v in rng.uniform(0.15, 0.36, 2) * SIZE)  # 3 panels cover at most 39 %
        x0, y0 = (int(v) for v in rng.integers(0, SIZE - np.array([w, h])))
        img[y0:y0 + h, x0:x0 + w] = _ink(rng)
        if rng.random() < 0.5:
            cv2.rectangle(img, (x0, y0), (x0 + w - 1, y0 + h - 1), _dark(rng), 2)
    ink = _dark(rng)
    _text(img, rng, _word(rng, 3, 7), (SIZE * rng.uniform(0.35, 0.65), SIZE * rng.uniform(0.2, 0.35)),
          SIZE * rng.uniform(0.08, 0.14), ink, bold=True)
    _text_lines(img, rng, (int(0.12 * SIZE), int(0.55 * SIZE), int(0.88 * SIZE), int(0.9 * SIZE)), ink,
                int(rng.integers(2, 6)))


def _periodic_noise(rng: np.random.Generator, features: float) -> np.ndarray:
    """(SIZE, SIZE) smooth noise that tiles, its values ranked to a uniform 0..1 (so a threshold t
    keeps the share t of the pixels below it); about ``features`` blobs per side."""
    f = np.fft.fftfreq(SIZE)
    k2 = f[:, None] ** 2 + f[None, :] ** 2
    spectrum = np.fft.fft2(rng.normal(size=(SIZE, SIZE))) * np.exp(-k2 * (SIZE / features) ** 2)
    field = np.real(np.fft.ifft2(spectrum)).ravel()
    ranks = np.empty(field.size)
    ranks[np.argsort(field)] = np.arange(field.size) / field.size
    return ranks.reshape(SIZE, SIZE)


def _noise(img: np.ndarray, rng: np.random.Generator) -> None:
    """Blobs of two inks, the second inside the first, over 5-45 % of the print, sometimes outlined."""
    t = _periodic_noise(rng, rng.uniform(3.0, 12.0))
    levels = np.sort(rng.uniform(GROUND_SHARE + 0.1, 0.95, 2))
    for k, lo in enumerate(levels):
        hi = levels[k + 1] if k + 1 < len(levels) else 1.01
        img[(t >= lo) & (t < hi)] = _ink(rng)
    if rng.random() < 0.5:
        img[np.abs(t - levels[0]) < 0.004] = _dark(rng)


def _dots(img: np.ndarray, rng: np.random.Generator) -> None:
    """A staggered grid of 3-9 dots per side, sometimes ringed."""
    per_side = int(rng.integers(3, 10))
    pitch = SIZE / per_side
    radius = pitch * rng.uniform(0.12, 0.3)
    ink, ring = _ink(rng), _dark(rng) if rng.random() < 0.3 else None
    for row in range(per_side):
        for col in range(per_side):
            cx = (col + 0.5 * (row % 2) + rng.normal(0, 0.04)) * pitch
            cy = (row + 0.5 + rng.normal(0, 0.04)) * pitch
            for dx in (-SIZE, 0, SIZE):  # drawn across the left and right edges too, so the print tiles
                centre = (int(cx + dx), int(cy))
                cv2.circle(img, centre, int(radius), ink, -1, cv2.LINE_AA)
                if ring is not None:
                    cv2.circle(img, centre, int(radius), ring, 1, cv2.LINE_AA)


def _badge(img: np.ndarray, rng: np.random.Generator, centre: tuple[int, int], radius: int) -> None:
    """A logo-like shape: a disc, star or diamond in one colour with a letter in another."""
    color = _ink(rng)
    shape = int(rng.integers(3))
    if shape == 0:
        cv2.circle(img, centre, radius, color, -1, cv2.LINE_AA)
    else:
        points = 10 if shape == 1 else 4
        ang = np.linspace(0, 2 * np.pi, points, endpoint=False) + rng.uniform(0, np.pi)
        r = np.where(np.arange(points) % 2 == 0, radius, radius * (0.5 if shape == 1 else 0.8))
        poly = np.c_[centre[0] + r * np.cos(ang), centre[1] + r * np.sin(ang)].astype(np.int32)
        cv2.fillPoly(img, [poly], color, cv2.LINE_AA)
    _text(img, rng, _word(rng, 1, 1), centre, radius * 0.9, _dark(rng) if rng.random() < 0.5 else WHITE,
          bold=True)


def _barcode(img: np.ndarray, rng: np.random.Generator, x0: int, y0: int) -> None:
    """Bars of random widths on a white patch whose top left corner is pixel (x0, y0)."""
    w, h = int(SIZE * 0.18), int(SIZE * 0.1)
    img[y0 - 2:y0 + h + 2, x0 - 2:x0 + w + 2] = WHITE
    x = x0
    while x < x0 + w:
        bar = int(rng.integers(1, 4))
        img[y0:y0 + h, x:min(x + bar, x0 + w)] = _rgb([0.05] * 3)
        x += bar + int(rng.integers(1, 4))


def _label(img: np.ndarray, rng: np.random.Generator) -> None:
    """A label band (22-32 % of the print) with a name, lettering and a badge; lettering and
    sometimes a barcode above it."""
    # The band sits below the tile's middle (a face's or a profile's centre), so the ground shows
    # around it on small faces too; image row 0 is the tile's top (v = 1).
    centre, height = rng.uniform(0.25, 0.35), rng.uniform(0.22, 0.32)
    top, bottom = int(SIZE * (1 - centre - height / 2)), int(SIZE * (1 - centre + height / 2))
    band = _ink(rng)
    img[top:bottom] = band
    for edge in (top, bottom):
        if rng.random() < 0.6:
            img[max(edge - 3, 0):edge + 3] = _ink(rng)
    ink = _dark(rng) if rng.random() < 0.7 else WHITE
    brand_x = SIZE * rng.uniform(0.5, 0.6)
    _text(img, rng, _word(rng, 3, 6), (brand_x, (top + bottom) / 2 - (bottom - top) * 0.12),
          (bottom - top) * rng.uniform(0.3, 0.42), ink, bold=True, width=SIZE * 0.6)
    _text_lines(img, rng, (int(brand_x - SIZE * 0.25), int(top + (bottom - top) * 0.62), int(brand_x + SIZE * 0.25),
                           int(bottom - (bottom - top) * 0.05)), ink, int(rng.integers(1, 3)))
    _badge(img, rng, (int(SIZE * rng.uniform(0.08, 0.16)), int((top + bottom) / 2)), int((bottom - top) * 0.3))
    _text_lines(img, rng, (int(0.1 * SIZE), int(0.2 * SIZE), int(0.7 * SIZE), top - 10), _dark(rng),
                int(rng.integers(1, 4)))
    if rng.random() < 0.5:
        _barcode(img, rng, int(SIZE * 0.72), int(0.06 * SIZE))


def _carton(img: np.ndarray, rng: np.random.Generator) -> None:
    """A full-bleed ground ink (white one time in five), 1-3 large fields of other inks (a band of
    20-50 % of the height, a slanted field, a panel of 35-70 % a side or a disc), a bold name over
    them, sometimes a badge, and lines of lettering."""
    img[:] = WHITE if rng.random() < 0.2 else _ink(rng)
    y, x = np.mgrid[0:SIZE, 0:SIZE] / SIZE
    for _ in range(int(rng.integers(1, 4))):
        kind = int(rng.integers(4))
        ink = _ink(rng) if rng.random() < 0.8 else (WHITE if rng.random() < 0.5 else _dark(rng))
        if kind == 0:
            top = rng.uniform(0, 0.7)
            field = (y >= top) & (y < top + rng.uniform(0.2, 0.5))
        elif kind == 1:
            field = (y + rng.uniform(-1, 1) * x) % 1.0 < rng.uniform(0.3, 0.6)
        elif kind == 2:
            w, h = rng.uniform(0.35, 0.7, 2)
            x0, y0 = rng.uniform(0, 1 - w), rng.uniform(0, 1 - h)
            field = (x >= x0) & (x < x0 + w) & (y >= y0) & (y < y0 + h)
        else:
            field = (x - rng.uniform(0.2, 0.8)) ** 2 + (y - rng.uniform(0.2, 0.8)) ** 2 < rng.uniform(0.15, 0.35) ** 2
        img[field] = ink
    ink = _dark(rng) if rng.random() < 0.6 else WHITE
    _text(img, rng, _word(rng, 3, 7), (SIZE * rng.uniform(0.35, 0.65), SIZE * rng.uniform(0.25, 0.5)),
          SIZE * rng.uniform(0.12, 0.22), ink, bold=True)
    if rng.random() < 0.6:
        _badge(img, rng, (int(SIZE * rng.uniform(0.15, 0.85)), int(SIZE * rng.uniform(0.6, 0.85))),
               int(SIZE * rng.uniform(0.06, 0.12)))
    _text_lines(img, rng, (int(0.12 * SIZE), int(0.62 * SIZE), int(0.88 * SIZE), int(0.92 * SIZE)), ink,
                int(rng.integers(1, 4)))


DRAW = {"stripes": _stripes, "blocks": _blocks, "noise": _noise, "dots": _dots, "label": _label, OWN_COLOURS: _carton}


def _image(family: str, rng: np.random.Generator) -> np.ndarray:
    """(SIZE, SIZE, 3) uint8 image of ``family`` drawn from ``rng``."""
    img = _ground(rng)
    DRAW[family](img, rng)
    return img


def object_texture_path(name: str, cache_dir: Path) -> Path:
    """The PNG of object texture ``name`` (``label/07``), generated on first use."""
    family, _, variant = name.partition("/")
    if family not in FAMILIES or not variant.isdigit():
        raise InputError(f"object texture {name!r}: expected <family>/<variant> with family in {', '.join(FAMILIES)}")
    return cached_png(Path(cache_dir) / "object_textures" / VERSION / f"{family}_{variant}.png",
                      f"{VERSION}/{name}", lambda rng: _image(family, rng))


def random_object_texture(rng: np.random.Generator, packaging: float) -> str:
    """A random object texture name: a ``carton`` print with probability ``packaging``, else one of
    the ``PRINT_FAMILIES``; draws the same numbers whatever it picks (with ``packaging`` 0 one
    fewer, the draws of the versions before packaging)."""
    carton = packaging > 0 and rng.random() < packaging
    family = PRINT_FAMILIES[int(rng.integers(len(PRINT_FAMILIES)))]
    return f"{OWN_COLOURS if carton else family}/{int(rng.integers(VARIANTS)):02d}"


def own_colours(name: str | None) -> bool:
    """Whether object texture ``name`` (None: no texture) is shown in its own colours (its object
    has no colour)."""
    return name is not None and name.partition("/")[0] == OWN_COLOURS
