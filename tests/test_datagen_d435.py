"""The D435 depth model (``--depth-noise d435``) on depth images of known geometry: noise grows with
the square of the distance at Intel's figure, the band an occluding edge shadows from the second
imager is invalid, values come in 1 mm steps, grazing, dark and too-near surfaces are lost; a
generated scene keeps most of its depth; the five real OSD frames give a sanity range."""
from __future__ import annotations

import numpy as np
import pytest
from datagen_fixtures import cache_dir, tiny_config  # noqa: F401
from test_convert_osd import REAL_OSD

import manifests
from datagen.d435 import BASELINE, d435, min_range, rms_error, view_angle
from datagen.noise import DEPTH_UNIT
from datagen.pipeline import run

W, H = 640, 480
K = np.array([[615.0, 0.0, 319.5], [0.0, 615.0, 239.5], [0.0, 0.0, 1.0]])


def plane(z: float) -> np.ndarray:
    return np.full((H, W), z, np.float32)


def test_noise_grows_with_the_square_of_the_distance():
    rng = np.random.default_rng(0)
    spread = {}
    for z in (0.5, 1.0, 2.0):
        noisy = d435(plane(z), K, rng)
        assert (noisy > 0).mean() > 0.999
        spread[z] = float(np.std(noisy[noisy > 0] - z))
    assert rms_error(0.5) == pytest.approx(0.00094, abs=0.00005) and rms_error(1.0) == pytest.approx(0.0037, abs=0.0001)
    assert spread[0.5] == pytest.approx(np.hypot(rms_error(0.5), DEPTH_UNIT / 12 ** 0.5), rel=0.1)
    assert spread[1.0] == pytest.approx(rms_error(1.0), rel=0.05)
    assert spread[2.0] == pytest.approx(rms_error(2.0), rel=0.05)
    assert spread[2.0] / spread[1.0] == pytest.approx(4.0, rel=0.08) and spread[2.0] < 0.02 * 2.0


def test_values_come_in_depth_unit_steps_and_repeat_for_a_seed():
    noisy = d435(plane(0.7), K, np.random.default_rng(3))
    steps = noisy[noisy > 0] / DEPTH_UNIT
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-3)
    assert np.array_equal(noisy, d435(plane(0.7), K, np.random.default_rng(3)))
    assert not np.array_equal(noisy, d435(plane(0.7), K, np.random.default_rng(4)))


def test_the_band_a_nearer_edge_shadows_is_invalid():
    depth = plane(1.0)
    depth[100:380, 300:400] = 0.5
    noisy = d435(depth, K, np.random.default_rng(1))
    band = K[0, 0] * BASELINE * (1 / 0.5 - 1 / 1.0)
    width = int(np.floor(band))
    rows = slice(120, 360)
    assert (noisy[rows, 300 - width + 1:300] == 0).mean() > 0.99, "the band left of the near box"
    assert (noisy[rows, 300 - width - 8:300 - width - 1] > 0).mean() > 0.99, "beyond the band"
    assert (noisy[rows, 400:420] > 0).mean() > 0.99, "no band on the side towards the second imager"
    assert (noisy[rows, 302:398] > 0).mean() > 0.99


def test_grazing_dark_and_too_near_surfaces_are_lost():
    u = np.arange(W)[None, :].repeat(H, axis=0)
    for angle, lost in ((40, False), (60, False), (85, True)):
        slope = np.tan(np.radians(angle))   # a plane turned about the image's vertical axis
        depth = (0.8 / (1 - slope * (u - K[0, 2]) / K[0, 0])).astype(np.float32)
        depth[(depth <= 0) | (depth > 5)] = 0
        centre = view_angle(depth.astype(np.float64), K)[H // 2, W // 2 - 20:W // 2 + 20]
        assert np.degrees(centre).mean() == pytest.approx(angle, abs=1.5)
        kept = (d435(depth, K, np.random.default_rng(0))[:, W // 2 - 20:W // 2 + 20] > 0).mean()
        assert (kept < 0.05) if lost else (kept > 0.99)
    rgb = np.full((H, W, 3), 200, np.uint8)
    rgb[:, :W // 2] = 3
    noisy = d435(plane(0.6), K, np.random.default_rng(0), rgb)
    assert (noisy[:, :W // 2] == 0).all() and (noisy[:, W // 2:] > 0).mean() > 0.999
    assert min_range() == pytest.approx(0.17, abs=0.01) and (d435(plane(0.15), K, np.random.default_rng(0)) == 0).all()


def test_a_generated_scene_keeps_most_of_its_depth(cache_dir, tmp_path):
    path = run(tiny_config(cache_dir, scenes=1, views=2, width=320, height=240, depth_noise="d435"), tmp_path / "d",
               workers=1, show_progress=False)
    for sample in manifests.load(path):
        assert sample.meta["depth_noise"] == "d435"
        assert 0.0 < (sample.depth == 0).mean() < 0.12
        steps = sample.depth[sample.depth > 0] / DEPTH_UNIT
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-3)


def local_noise(depth: np.ndarray, window: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) rms residual (m) of a plane fitted to each fully valid ``window`` x ``window``
    neighbourhood, and its mean depth (NaN where the window has an invalid pixel)."""
    import cv2

    def box(x):
        return cv2.boxFilter(x, -1, (window, window), borderType=cv2.BORDER_REPLICATE)
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    mean = box(depth)
    spread = box(depth * depth) - mean ** 2
    for x in (u, v):
        slope = box(depth * x) - mean * box(x)
        spread -= slope ** 2 / (box(x * x) - box(x) ** 2)
    full = box((depth > 0).astype(np.float64)) > 0.999
    return np.where(full, np.sqrt(np.clip(spread, 0.0, None)), np.nan), np.where(full, mean, np.nan)


def test_local_noise_measures_the_model():
    noise, mean = local_noise(d435(plane(1.0), K, np.random.default_rng(0)).astype(np.float64))
    assert np.nanmedian(noise) == pytest.approx(rms_error(1.0) * np.sqrt(46 / 49), rel=0.1)


@pytest.mark.skipif(not REAL_OSD.is_dir(), reason="real OSD frames not available")
def test_sanity_range_against_the_five_real_osd_frames():
    """Kinect-type frames, not D435 ones, so a sanity range only: they lose 22-27 % of their depth
    (a D435 on such scenes far less), their depth comes in 1 mm steps, and their local noise grows
    with distance and is within a factor 4 below the model's at the same distance."""
    from converters.images import read_depth
    for path in sorted((REAL_OSD / "disparity").glob("*.png")):
        real = read_depth(path, (480, 640)).astype(np.float64) * 1e-3
        assert 0.2 < (real == 0).mean() < 0.3
        steps = real[real > 0] / DEPTH_UNIT
        assert np.allclose(steps, np.round(steps))
        noise, mean = local_noise(real)
        near = np.nanmedian(noise[(mean > 0.5) & (mean < 0.7) & (noise < 0.01)])
        far = np.nanmedian(noise[(mean > 0.9) & (mean < 1.2) & (noise < 0.01)])
        assert far > 1.6 * near, "noise grows with distance"
        for value, z in ((near, 0.6), (far, 1.05)):
            assert rms_error(z) / 4 < value < rms_error(z)
