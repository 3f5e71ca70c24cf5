"""Basic colour names: known colours get their term, sRGB -> CIELAB matches reference values,
shaded or underexposed pixels are named by their lit colour, and the generator records each object's name
(recoloured objects from their colour, assets with their own colours from their albedo), while
provenance made before it still reads."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from datagen_fixtures import cache_dir, tiny_config  # noqa: F401
from target_fixtures import cartons_sample

from amodal.grasp.targets import instance_names
from datagen.colour_names import NAMES, PALETTE, colour_name, pixels_colour_name, srgb_to_lab
from datagen.object_colours import recorded_colour_name
from datagen.object_textures import own_colours
from datagen.pipeline import scene_samples, tasks
from datagen.scene import Scene


@pytest.mark.parametrize("rgb, name", [
    ((1.0, 0.0, 0.0), "red"), ((0.0, 1.0, 0.0), "green"), ((0.0, 0.0, 1.0), "blue"), ((1.0, 1.0, 1.0), "white"),
    ((0.0, 0.0, 0.0), "black"), ((0.5, 0.5, 0.5), "gray"), ((0.5, 0.3, 0.1), "brown"), ((1.0, 0.5, 0.0), "orange"),
    ((1.0, 0.75, 0.8), "pink"), ((0.5, 0.0, 0.5), "purple"), ((1.0, 1.0, 0.0), "yellow")])
def test_known_colours_get_their_basic_term(rgb, name):
    assert colour_name(rgb) == name
    assert colour_name(np.round(np.array(rgb) * 255).astype(np.uint8)) == name   # 8-bit values alike
    assert colour_name(list(rgb) + [1.0]) == name                                # RGBA: alpha ignored


def test_the_palette_is_the_eleven_basic_terms():
    assert set(NAMES) == {"black", "white", "gray", "red", "orange", "yellow", "green", "blue", "purple", "pink",
                          "brown"}
    for name, prototypes in PALETTE.items():
        assert all(colour_name(p) == name for p in prototypes)


def test_srgb_to_lab_against_reference_values():
    np.testing.assert_allclose(srgb_to_lab([1.0, 1.0, 1.0]), [100.0, 0.0, 0.0], atol=1e-3)
    np.testing.assert_allclose(srgb_to_lab([0.0, 0.0, 0.0]), [0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(srgb_to_lab([1.0, 0.0, 0.0]), [53.2408, 80.0925, 67.2032], atol=1e-3)
    np.testing.assert_allclose(srgb_to_lab(np.array([[[128, 128, 128]]], np.uint8))[0, 0], [53.585, 0.0, 0.0],
                               atol=1e-3)


def test_shaded_pixels_are_named_by_their_lit_colour():
    image = np.zeros((10, 10, 3), np.uint8)
    image[:4] = 250                  # the lit side of a white object
    image[4:] = 125                  # its side in shadow, most of its pixels
    mask = np.ones((10, 10), bool)
    assert colour_name(np.median(image.reshape(-1, 3), axis=0) / 255) == "gray"
    assert pixels_colour_name(image, mask) == "white"
    dim = (image * 0.6).astype(np.uint8)   # underexposed: its bright reference is brought to full scale
    assert pixels_colour_name(dim, mask) == "white" and pixels_colour_name(dim, mask, gain=1.0) == "gray"
    image[:4] = (200, 30, 30)
    image[4:] = (60, 10, 10)
    assert pixels_colour_name(image, mask) == "red"
    assert pixels_colour_name(image, np.zeros_like(mask)) is None


def test_generated_objects_record_their_colour_name(cache_dir):
    config = tiny_config(cache_dir, scenes=2, views=1, classes=["box", "duck", "pybullet_mug"], foam_depth=(0.0, 0.0))
    objects = [obj for task in tasks(config) for sample, _ in scene_samples(config, task)
               for obj in sample.meta["scene"]["objects"]]
    own = {"duck": "yellow", "pybullet_mug": "red"}                # from their albedo (texture, URDF material)
    assert {obj["category"] for obj in objects} == {"box", "duck", "pybullet_mug"}
    for obj in objects:
        if own_colours(obj["texture"]):
            assert obj["color"] is None and obj["color_name"] in PALETTE, "a packaging print: its albedo's name"
        elif obj["color"] is None:
            assert obj["color_name"] == own[obj["category"]]
        else:
            assert obj["color_name"] == colour_name(obj["color"])


def test_provenance_without_colour_names_still_reads(tmp_path):
    sample = cartons_sample(tmp_path)
    old = copy.deepcopy(sample.meta)
    for obj in old["scene"]["objects"]:
        del obj["color_name"]
    scene = Scene.from_dict(old["scene"])
    assert [o.color_name for o in scene.objects] == [None] * 3
    assert [recorded_colour_name(o) for o in old["scene"]["objects"]] == ["red", "blue", "red"]   # from color
    for obj in old["scene"]["objects"]:
        obj["color"] = None                                        # an asset with its own colours
    assert recorded_colour_name(old["scene"]["objects"][0]) is None
    sample.meta = old
    assert instance_names(sample) == [("red", "box"), ("blue", "box"), ("red", "box")]   # from the pixels
