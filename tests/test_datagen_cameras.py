"""Camera views and intrinsics: drawn views lie in their elevation and distance ranges and look
at points over the drop area, straight-down views work, kinect and explicit intrinsics, the
view geometry each sample records, and bad ranges or camera specs refused in one line."""
from __future__ import annotations

import numpy as np
import pytest
from datagen_fixtures import cache_dir, tiny_config  # noqa: F401

from amodal.cli import main
from datagen.cameras import ViewRange, parse_camera, sample_camera, view_geometry
from datagen.compose import compose, drop_area
from datagen.config import GenerateConfig
from datagen.pipeline import scene_samples, tasks
from manifests.errors import ConfigError

AREA = [-0.2, -0.1, 0.1, 0.15]
SURFACE = 0.01


def _geometry(pose, surface: float):
    """Elevation (deg), distance (m), height (m) and look-at point of a pose, computed here from
    its eye and optical axis alone."""
    pose = np.asarray(pose)
    eye, axis = pose[:3, 3], pose[:3, 2]
    t = (surface - eye[2]) / axis[2]
    target = eye + t * axis
    return np.degrees(np.arcsin(-axis[2])), t, eye[2] - surface, target


def _views(views: ViewRange, n: int = 400, width: int = 96, height: int = 72):
    rng = np.random.default_rng(5)
    return [sample_camera(rng, AREA, SURFACE, width, height, views) for _ in range(n)]


def test_drawn_views_fill_their_ranges_and_look_over_the_area():
    cams = _views(ViewRange(elevation=(30.0, 50.0), distance=(0.6, 0.9)))
    el, dist, height, target = (np.array(v) for v in zip(*(_geometry(c.world_from_camera, SURFACE) for c in cams)))
    assert 30.0 - 1e-9 <= el.min() < 31.0 and 49.0 < el.max() <= 50.0 + 1e-9
    assert 0.6 - 1e-9 <= dist.min() < 0.61 and 0.89 < dist.max() <= 0.9 + 1e-9
    assert np.allclose(height, dist * np.sin(np.radians(el)))
    x0, y0, x1, y1 = AREA
    assert np.allclose(target[:, 2], SURFACE)
    assert (target[:, 0] >= x0).all() and (target[:, 0] <= x1).all()
    assert (target[:, 1] >= y0).all() and (target[:, 1] <= y1).all()
    # uniform over the area, not bunched near its centre: reaching its edges, spread as a uniform draw is
    for axis, lo, hi in ((0, x0, x1), (1, y0, y1)):
        span = hi - lo
        assert target[:, axis].min() < lo + 0.02 * span and target[:, axis].max() > hi - 0.02 * span
        assert abs(target[:, axis].std() / (span / np.sqrt(12)) - 1) < 0.1
    for cam, e, d, h in zip(cams[:20], el, dist, height):
        g = view_geometry(cam, SURFACE)
        assert np.allclose([g["elevation_deg"], g["distance_m"], g["height_m"]], [e, d, h])


def test_azimuth_is_the_direction_from_the_target_to_the_camera():
    for cam in _views(ViewRange(elevation=(25.0, 89.0), distance=(0.5, 1.0)), n=50):
        g = view_geometry(cam, SURFACE)
        *_, target = _geometry(cam.world_from_camera, SURFACE)
        eye = np.asarray(cam.world_from_camera)[:3, 3]
        assert np.isclose(g["azimuth_deg"], np.degrees(np.arctan2(*(eye - target)[1::-1])) % 360)


def test_straight_down_views_work():
    cams = _views(ViewRange(elevation=(90.0, 90.0), distance=(0.5, 0.5)), n=20)
    for cam in cams:
        pose = np.asarray(cam.world_from_camera)
        assert np.isfinite(pose).all() and np.allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3))
        assert np.allclose(pose[:3, 2], [0.0, 0.0, -1.0])
        g = view_geometry(cam, SURFACE)
        assert np.isclose(g["elevation_deg"], 90.0) and np.isclose(g["height_m"], 0.5)
        assert np.isclose(g["distance_m"], 0.5) and 0.0 <= g["azimuth_deg"] < 360.0
    assert np.ptp([view_geometry(c, SURFACE)["azimuth_deg"] for c in cams]) > 90


def test_kinect_intrinsics_scale_to_the_image():
    assert np.array_equal(parse_camera("kinect", 640, 480), [[525, 0, 319.5], [0, 525, 239.5], [0, 0, 1]])
    assert np.allclose(parse_camera("kinect", 96, 72), [[78.75, 0, 47.5], [0, 78.75, 35.5], [0, 0, 1]])
    cams = _views(ViewRange(elevation=(30.0, 40.0), distance=(0.6, 0.7), camera="kinect"), n=3)
    assert all(np.allclose(c.K, parse_camera("kinect", 96, 72)) for c in cams)


def test_d435_intrinsics_are_drawn_per_view():
    assert parse_camera("d435", 640, 480) is None
    K = np.array([c.K for c in _views(ViewRange(elevation=(30.0, 40.0), distance=(0.6, 0.7)), n=50)])
    fx = K[:, 0, 0] * 640 / 96
    assert fx.min() >= 600 and fx.max() <= 625 and np.ptp(fx) > 10
    assert np.abs(K[:, 0, 2] - 47.5).max() < 3 and np.abs(K[:, 1, 2] - 35.5).max() < 3


def test_explicit_intrinsics_are_used_as_given():
    K = parse_camera("90.5, 91,40.25,30", 96, 72)
    assert np.array_equal(K, [[90.5, 0, 40.25], [0, 91, 30], [0, 0, 1]])
    cam = _views(ViewRange(elevation=(30.0, 40.0), distance=(0.6, 0.7), camera="90.5,91,40.25,30"), n=1)[0]
    assert np.array_equal(cam.K, K)


@pytest.mark.parametrize("spec", ["1,2,3", "1,2,3,4,5", "a,b,c,d", "", "kinect2", "0,500,300,200", "500,500,-1,200",
                                  "nan,500,300,200", "inf,500,300,200", "500,500,640,200", "500,500,300,480"])
def test_bad_camera_specs_are_config_errors(spec):
    with pytest.raises(ConfigError) as raised:
        parse_camera(spec, 640, 480)
    assert raised.value.field == "camera" and "\n" not in str(raised.value)


@pytest.mark.parametrize("changes, message", [
    ({"elevation": (60.0, 30.0)}, "elevation=(60.0, 30.0): given as HI:LO"),
    ({"elevation": (0.0, 30.0)}, "elevation=(0.0, 30.0): need 0 < LO <= HI <= 90 degrees"),
    ({"elevation": (30.0, 91.0)}, "need 0 < LO <= HI <= 90 degrees"),
    ({"distance": (1.0, 0.5)}, "distance=(1.0, 0.5): given as HI:LO"),
    ({"distance": (0.05, 1.0)}, "need 0.1 <= LO <= HI <= 3.5 m"),
    ({"distance": (0.5, 3.8)}, "far plane is at 4 m"),
    ({"camera": "1,2,3"}, "camera='1,2,3': use d435 or kinect"),
])
def test_config_refuses_bad_views(changes, message):
    with pytest.raises(ConfigError) as raised:
        GenerateConfig(**changes).validate()
    assert message in str(raised.value)
    GenerateConfig(elevation=(90.0, 90.0), distance=(0.1, 3.5), camera="kinect").validate()


def test_compose_looks_over_the_drop_area_of_each_setup(cache_dir):
    for setup in ("tabletop", "bin"):
        config = tiny_config(cache_dir, setup=setup, views=6, elevation=(40.0, 45.0), distance=(0.7, 0.8))
        lib = config.library()
        for seed in range(3):
            scene = compose(seed, config.ranges(lib), lib)
            x0, y0, x1, y1 = drop_area(scene.setup)
            for cam in scene.cameras:
                el, dist, _, target = _geometry(cam.world_from_camera, scene.setup.floor)
                assert 40.0 - 1e-9 <= el <= 45.0 + 1e-9 and 0.7 - 1e-9 <= dist <= 0.8 + 1e-9
                assert x0 <= target[0] <= x1 and y0 <= target[1] <= y1


def test_samples_record_their_view_geometry(cache_dir):
    config = tiny_config(cache_dir, scenes=1, setup="bin", elevation=(30.0, 40.0), distance=(0.6, 0.7),
                         camera="kinect", objects_per_scene=(2, 2), foam_depth=(0.0, 0.0))
    for sample, _ in scene_samples(config, tasks(config)[0]):
        g, floor = sample.meta["view_geometry"], sample.meta["scene"]["setup"]["bin_size"][3]
        assert set(g) == {"elevation_deg", "azimuth_deg", "distance_m", "height_m"}
        el, dist, height, _ = _geometry(sample.meta["camera"]["world_from_camera"], floor)
        assert np.allclose([g["elevation_deg"], g["distance_m"], g["height_m"]], [el, dist, height])
        assert 30.0 <= g["elevation_deg"] <= 40.0 and 0.6 <= g["distance_m"] <= 0.7
        assert np.allclose(sample.K, parse_camera("kinect", 96, 72))


@pytest.mark.parametrize("args, message", [
    (["--elevation", "60:30"], "argument --elevation: 60:30: LO must not exceed HI"),
    (["--distance", "1.2:0.5"], "argument --distance: 1.2:0.5: LO must not exceed HI"),
])
def test_cli_refuses_a_range_given_high_to_low(tmp_path, capsys, args, message):
    out = tmp_path / "bad"
    with pytest.raises(SystemExit) as exit_:
        main(["generate", "--out", str(out), *args])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and [line for line in err.splitlines() if "error" in line] == [
        f"amodal generate: error: {message} (give the low end first)"]
    assert not out.exists()


def test_cli_refuses_a_bad_camera_in_one_line(tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["generate", "--out", str(out), "--camera", "1,2,3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("amodal: error: --camera: camera='1,2,3': use d435 or kinect") and "\n" not in err
    assert not out.exists()
