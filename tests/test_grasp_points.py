"""Grasp points: pixel, axes, robust depth, back-projection and the top-grasp pose on known geometry."""
import numpy as np
import pytest

from amodal.grasp.points import (
    GraspPointError,
    back_project,
    grasp_pixel,
    principal_axes,
    project,
    robust_depth,
    top_grasp,
    yaw_of,
)
from manifests.errors import InputError

K = np.array([[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]])


def looking_down(height: float) -> np.ndarray:
    """world_from_camera of a camera ``height`` m above the origin looking straight down
    (image x = world x, image y = world -y)."""
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[2, 3] = height
    return pose


def test_back_projection_of_a_plane_at_known_distance():
    # a horizontal plane 0.3 m below a downward camera: every pixel back-projects onto it
    pose = looking_down(0.5)
    for u, v in [(319.5, 239.5), (0.0, 0.0), (639.0, 100.0)]:
        camera_point = back_project(np.array([u, v]), 0.3, K)
        assert camera_point[2] == pytest.approx(0.3)
        assert camera_point[0] == pytest.approx((u - 319.5) * 0.3 / 600.0)
        world = pose[:3, :3] @ camera_point + pose[:3, 3]
        assert world[2] == pytest.approx(0.2)
        np.testing.assert_allclose(project(world, K, pose), [u, v], atol=1e-9)
    pixels, depths = np.array([[319.5, 0.0, 639.0], [239.5, 0.0, 100.0]]), np.array([0.3, 0.5, 1.2])
    columns = back_project(pixels, depths, K)
    assert columns.shape == (3, 3)
    for i in range(3):
        np.testing.assert_allclose(columns[:, i], back_project(pixels[:, i], depths[i], K), rtol=1e-12)


def test_top_grasp_of_a_rotated_box_seen_from_above():
    # a 0.12 x 0.04 m box top 0.45 m below the camera, long side along world (cos 30, sin 30)
    h, w = 480, 640
    pose, depth_m = looking_down(0.5), 0.45
    v, u = np.mgrid[0:h, 0:w]
    x = (u - K[0, 2]) * depth_m / K[0, 0]
    y = -(v - K[1, 2]) * depth_m / K[1, 1]
    centre, angle = np.array([0.02, -0.01]), np.radians(30)
    along = (x - centre[0]) * np.cos(angle) + (y - centre[1]) * np.sin(angle)
    across = -(x - centre[0]) * np.sin(angle) + (y - centre[1]) * np.cos(angle)
    mask = (np.abs(along) <= 0.06) & (np.abs(across) <= 0.02)
    depth = np.where(mask, depth_m, 0.8).astype(np.float32)
    grasp = top_grasp(mask, depth, K, pose)
    np.testing.assert_allclose(grasp.point_world, [centre[0], centre[1], 0.05], atol=1e-3)
    assert grasp.depth == pytest.approx(depth_m)
    # fingers close across the long side: yaw = 30 + 90 = 120 degrees, folded to -60
    assert np.degrees(grasp.yaw) == pytest.approx(-60.0, abs=0.5)
    r = grasp.rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r[:, 2], [0, 0, -1])
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(grasp.matrix[:3, 3], grasp.point_world)
    assert grasp.width == pytest.approx(0.04, abs=0.002)


def test_centroid_and_innermost_point_of_a_curved_mask():
    # an L-shaped mask: its centroid lies off the mask, the innermost point inside it
    mask = np.zeros((100, 100), bool)
    mask[10:90, 10:30] = True
    mask[70:90, 10:90] = True
    c = grasp_pixel(mask, "centroid")
    assert not mask[int(round(c[1])), int(round(c[0]))]
    p = grasp_pixel(mask, "innermost")
    assert mask[int(p[1]), int(p[0])]
    outside_v, outside_u = np.nonzero(~np.pad(mask, 1))
    clearance = np.sqrt((outside_u - 1 - p[0]) ** 2 + (outside_v - 1 - p[1]) ** 2).min()
    assert clearance >= 10  # on the ridge of the 20-px wide arms, as far from the edge as can be
    with pytest.raises(InputError, match="grasp point method 'middle'"):
        grasp_pixel(mask, "middle")


def test_principal_axes_of_a_tilted_ellipse():
    v, u = np.mgrid[0:200, 0:200]
    a = np.radians(-35)
    du, dv = u - 100.0, v - 80.0
    along = du * np.cos(a) + dv * np.sin(a)
    across = -du * np.sin(a) + dv * np.cos(a)
    axes = principal_axes((along / 60) ** 2 + (across / 20) ** 2 <= 1)
    np.testing.assert_allclose(axes.centre, [100, 80], atol=0.05)
    assert abs(axes.major @ [np.cos(a), np.sin(a)]) == pytest.approx(1.0, abs=1e-4)
    assert axes.major @ axes.minor == pytest.approx(0.0)
    np.testing.assert_allclose(axes.extent, [121, 41], atol=1.5)


def test_robust_depth_ignores_invalid_pixels_and_outliers():
    depth = np.zeros((20, 20), np.float32)
    depth[8:13, 8:13] = 0.5
    depth[10, 10] = 0.0           # a hole at the pixel itself
    depth[9, 9] = np.nan
    depth[8, 8] = 3.0             # a flying pixel
    assert robust_depth(depth, np.array([10.2, 9.7])) == pytest.approx(0.5)
    with pytest.raises(GraspPointError, match=r"no valid depth within 5x5 px of pixel \(3, 3\)"):
        robust_depth(depth, np.array([3.0, 3.0]))


def test_empty_mask_and_yaw_folding():
    with pytest.raises(GraspPointError, match="mask: empty"):
        grasp_pixel(np.zeros((5, 5), bool))
    assert yaw_of(np.array([-1.0, 0.0])) == pytest.approx(0.0)
    assert yaw_of(np.array([0.0, -1.0])) == pytest.approx(np.pi / 2)
    assert yaw_of(np.array([-1.0, -1.0])) == pytest.approx(np.pi / 4)
