"""The strict image and JSON readers shared by the converters."""
import cv2
import numpy as np
import pytest
from convert_fixtures import truncate, write_png
from PIL import Image

from converters.images import read_color, read_depth, read_label_map, read_mask
from converters.source_files import read_json
from manifests.errors import InputError

RNG = np.random.default_rng(5)


def test_colour_png_jpeg_and_alpha(tmp_path):
    rgb = RNG.integers(0, 256, (12, 16, 3), dtype=np.uint8)
    write_png(tmp_path / "c.png", rgb)
    assert np.array_equal(read_color(tmp_path / "c.png", (12, 16)), rgb)
    rgba = np.dstack([rgb, np.full((12, 16), 7, np.uint8)])
    cv2.imwrite(str(tmp_path / "a.png"), cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGRA))
    assert np.array_equal(read_color(tmp_path / "a.png"), rgb)
    cv2.imwrite(str(tmp_path / "c.jpg"), np.full((12, 16, 3), 100, np.uint8))
    assert read_color(tmp_path / "c.jpg").shape == (12, 16, 3)
    truncate(tmp_path / "c.jpg")
    with pytest.raises(InputError, match=r"c\.jpg: truncated or not a JPEG"):
        read_color(tmp_path / "c.jpg")


def test_colour_of_wrong_kind_or_size(tmp_path):
    write_png(tmp_path / "g.png", np.zeros((12, 16), np.uint8))
    with pytest.raises(InputError, match="must be 3-channel 8-bit, got 1-channel uint8"):
        read_color(tmp_path / "g.png")
    write_png(tmp_path / "w.png", np.zeros((12, 16, 3), np.uint16))
    with pytest.raises(InputError, match="got 3-channel uint16"):
        read_color(tmp_path / "w.png")
    write_png(tmp_path / "s.png", np.zeros((12, 16, 3), np.uint8))
    with pytest.raises(InputError, match=r"s\.png: colour image is 16x12, expected 8x6"):
        read_color(tmp_path / "s.png", (6, 8))
    (tmp_path / "t.png").write_text("not an image")
    with pytest.raises(InputError, match="not a PNG file"):
        read_color(tmp_path / "t.png")


def test_depth_is_uint16_counts(tmp_path):
    counts = RNG.integers(0, 65535, (12, 16), dtype=np.uint16)
    write_png(tmp_path / "d.png", counts)
    assert np.array_equal(read_depth(tmp_path / "d.png", (12, 16)), counts)
    write_png(tmp_path / "d3.png", np.zeros((12, 16, 3), np.uint16))
    with pytest.raises(InputError, match="got 3-channel uint16"):
        read_depth(tmp_path / "d3.png", (12, 16))


def test_mask_channel_zero_rule(tmp_path):
    inside = RNG.random((12, 16)) > 0.5
    bgr = np.zeros((12, 16, 3), np.uint8)
    bgr[..., 2] = inside * 200          # red (channel 0 of the PNG) marks the inside
    bgr[..., 0] = ~inside * 255         # blue elsewhere must not count
    cv2.imwrite(str(tmp_path / "m.png"), bgr)
    assert np.array_equal(read_mask(tmp_path / "m.png", (12, 16)), inside)
    write_png(tmp_path / "m1.png", inside.astype(np.uint8))
    assert np.array_equal(read_mask(tmp_path / "m1.png", (12, 16)), inside)
    write_png(tmp_path / "m16.png", inside.astype(np.uint16))
    with pytest.raises(InputError, match="mask must be an 8-bit"):
        read_mask(tmp_path / "m16.png", (12, 16))


def test_palette_label_map_keeps_its_indices(tmp_path):
    labels = RNG.integers(0, 5, (12, 16), dtype=np.uint8)
    image = Image.fromarray(labels, mode="P")
    image.putpalette([255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9, 200, 200, 0])
    image.save(tmp_path / "p.png")
    assert np.array_equal(read_label_map(tmp_path / "p.png", (12, 16)), labels)


def test_json_faults_are_named(tmp_path):
    (tmp_path / "t.json").write_text('{"a": [1, 2')
    with pytest.raises(InputError, match=r"t\.json: truncated JSON"):
        read_json(tmp_path / "t.json")
    (tmp_path / "m.json").write_text('{"a": [1, 2}, "b": 3}')
    with pytest.raises(InputError, match=r"m\.json: malformed JSON"):
        read_json(tmp_path / "m.json")
