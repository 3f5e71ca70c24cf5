"""A colour camera's effects on the rendered RGB (each does what it says, deterministically, from
JSON-able parameters recorded in every generated sample), the colour of a colour temperature, and
the spread of the lights a scene draws."""
from __future__ import annotations

import json

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import cache_dir, connect, tiny_config  # noqa: F401

from datagen.colour_names import linear_to_srgb, srgb_to_linear
from datagen.colour_temperature import kelvin_to_rgb
from datagen.compose import LAMP_ELEVATION, LAMP_KELVIN, LIGHT_TOTAL, WINDOW_ELEVATION, WINDOW_KELVIN, _light
from datagen.pipeline import render_recorded, scene_samples, tasks
from datagen.rgb_effects import BLUR, CLEAN, JPEG_QUALITY, ON, REFERENCE_WIDTH, apply_effects, draw_effects
from datagen.scene import REFERENCE_IRRADIANCE

EFFECTS = tuple(ON)


def _only(name: str, value, seed: int = 0) -> dict:
    """Parameters with one effect on."""
    return {"seed": seed, **{n: None for n in EFFECTS}, name: value}


def _flat(value: int, shape=(120, 160)) -> np.ndarray:
    return np.full((*shape, 3), value, dtype=np.uint8)


def _encoded(linear: float) -> float:
    """8-bit sRGB value of a linear value."""
    return float(linear_to_srgb(np.array(linear)) * 255)


def _textured(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random((72, 96, 3)) * 255).astype(np.uint8)


def test_noise_raises_a_flat_images_variance_by_the_drawn_amount():
    x = float(srgb_to_linear(np.array(128 / 255)))
    slope = (_encoded(x + 1e-4) - _encoded(x - 1e-4)) / 2e-4
    for full_well, read in ((1000.0, 0.002), (6000.0, 0.0005)):
        out = apply_effects(_flat(128), _only("noise", {"full_well": full_well, "read": read})).astype(np.float64)
        expected = np.sqrt((slope * np.sqrt(x / full_well + read ** 2)) ** 2 + 1 / 12)  # plus 8-bit rounding
        assert out.std() == pytest.approx(expected, rel=0.05)
        assert out.mean() == pytest.approx(128, abs=0.3)


def test_blur_lowers_an_edges_gradient_the_more_the_wider_and_scales_with_the_image():
    def step(width: int, sigma: float | None) -> int:
        edge = _flat(40, (8, width))
        edge[:, width // 2:] = 220
        return int(np.abs(np.diff(apply_effects(edge, _only("blur", sigma)).astype(int)[..., 1], axis=1)).max())

    assert step(REFERENCE_WIDTH, None) == 180
    assert 180 > step(REFERENCE_WIDTH, BLUR[0]) > step(REFERENCE_WIDTH, BLUR[1])
    assert step(REFERENCE_WIDTH, BLUR[1]) < step(REFERENCE_WIDTH // 2, BLUR[1]) < 180


def test_exposure_and_white_balance_are_gains_in_linear_light_and_auto_white_balance_greys_the_mean():
    grey = _flat(100, (8, 8))
    x = float(srgb_to_linear(np.array(100 / 255)))
    brighter = apply_effects(grey, _only("exposure", 1.0))
    assert np.all(brighter == round(_encoded(2 * x)))
    tinted = apply_effects(grey, _only("white_balance", [1.2, 1.0, 0.8]))
    assert np.all(tinted == np.array([round(_encoded(1.2 * x)), 100, round(_encoded(0.8 * x))]))
    cast = _textured(2)
    cast[..., 2] //= 2
    means = [srgb_to_linear(apply_effects(cast, _only("auto_white_balance", a)) / 255).mean((0, 1))
             for a in (None, 0.5, 1.0)]
    assert means[0][2] < means[1][2] < means[2][2] == pytest.approx(means[2][1], rel=0.02)


def test_vignette_darkens_the_corners_and_gamma_the_mid_tones():
    out = apply_effects(_flat(200), _only("vignette", 0.3)).astype(int)
    assert out[60, 80, 0] == 200 and out[0, 0, 0] < out[30, 40, 0] < 200
    assert apply_effects(_flat(128), _only("gamma", 1.15))[0, 0, 0] < 128 < apply_effects(
        _flat(128), _only("gamma", 0.85))[0, 0, 0]


def test_jpeg_quality_changes_the_pixels_and_lower_quality_loses_more():
    rgb = _textured()
    low, high = (apply_effects(rgb, _only("jpeg_quality", q)) for q in JPEG_QUALITY)
    errors = [np.abs(img.astype(int) - rgb).mean() for img in (low, high)]
    assert not np.array_equal(low, high) and errors[0] > errors[1] > 0


def test_effects_are_deterministic_for_their_json_able_parameters():
    rgb = _textured(1)
    params = draw_effects(np.random.default_rng(3))
    params["noise"] = params["noise"] or {"full_well": 2000.0, "read": 0.001}
    loaded = json.loads(json.dumps(params))
    assert loaded == params
    assert np.array_equal(apply_effects(rgb, params), apply_effects(rgb, loaded))
    assert not np.array_equal(apply_effects(rgb, params), apply_effects(rgb, {**params, "seed": params["seed"] + 1}))
    assert draw_effects(np.random.default_rng(3)) == draw_effects(np.random.default_rng(3))
    assert apply_effects(rgb, None) is rgb
    assert np.array_equal(apply_effects(rgb, {"seed": 0, **{n: None for n in EFFECTS}}), rgb)


def test_draws_leave_some_images_clean_and_switch_each_effect_on_and_off():
    draws = [draw_effects(np.random.default_rng([9, k])) for k in range(400)]
    clean = np.mean([all(d[n] is None for n in EFFECTS) for d in draws])
    assert CLEAN * 0.5 < clean < CLEAN * 2
    for name, p in ON.items():
        share = np.mean([d[name] is not None for d in draws])
        assert share == pytest.approx(p * (1 - CLEAN), abs=0.08), name
    blurs = [d["blur"] for d in draws if d["blur"] is not None]
    qualities = {d["jpeg_quality"] for d in draws if d["jpeg_quality"] is not None}
    assert BLUR[0] <= min(blurs) < max(blurs) <= BLUR[1] and min(qualities) == JPEG_QUALITY[0]


def test_warm_light_is_reddish_and_cold_light_bluish():
    warm, daylight, cold = kelvin_to_rgb(2700), kelvin_to_rgb(6500), kelvin_to_rgb(10000)
    assert warm[0] == 1.0 and warm[0] > warm[1] > warm[2] and warm[2] < 0.3
    assert min(daylight) > 0.9
    assert cold[2] == 1.0 and cold[2] > cold[1] > cold[0]


def test_light_draws_cover_windows_and_ceiling_lamps():
    rng = np.random.default_rng(0)
    lights = [_light(rng, 0.3) for _ in range(400)]
    elevation = np.degrees([np.arcsin(lt.direction[2]) for lt in lights])
    kelvin = np.array([lt.temperature for lt in lights])
    total = np.array([lt.irradiance + lt.sky_irradiance for lt in lights]) / REFERENCE_IRRADIANCE
    assert elevation.min() < WINDOW_ELEVATION[0] + 3 and elevation.max() > LAMP_ELEVATION[1] - 3
    assert kelvin.min() < LAMP_KELVIN[0] + 100 and kelvin.max() > WINDOW_KELVIN[1] - 100
    assert LIGHT_TOTAL[0] <= total.min() < total.min() + 0.5 < total.max() <= LIGHT_TOTAL[1]
    assert all(lt.color == kelvin_to_rgb(lt.temperature) for lt in lights)
    assert {lt.angle <= 8.0 for lt in lights} == {True, False}


def test_generated_samples_record_their_effects_and_rebuild_with_them(cache_dir):
    """Same scenes with the effects on and off: off leaves the rendered RGB (as redrawn from its
    provenance), on is that RGB with the recorded effects, which a rebuild reproduces."""
    on_config = tiny_config(cache_dir, scenes=1, views=3, objects_per_scene=(1, 2), foam_depth=(0.0, 0.0))
    off_config = tiny_config(cache_dir, scenes=1, views=3, objects_per_scene=(1, 2), foam_depth=(0.0, 0.0),
                             rgb_effects=False)
    on = [s for s, _ in scene_samples(on_config, tasks(on_config)[0])]
    off = [s for s, _ in scene_samples(off_config, tasks(off_config)[0])]
    assert [s.meta["rgb_effects"] for s in off] == [None] * 3
    assert sum(not np.array_equal(a.rgb, b.rgb) for a, b in zip(on, off)) >= 2
    for a, b in zip(on, off):
        assert json.loads(json.dumps(a.meta["rgb_effects"])) == a.meta["rgb_effects"]
        assert np.array_equal(apply_effects(b.rgb, a.meta["rgb_effects"]), a.rgb)
        for sample in (a, b):
            client = connect()
            try:
                assert np.array_equal(render_recorded(sample.meta, client, on_config.library()).rgb, sample.rgb)
            finally:
                pb.disconnect(client)
