"""User mesh files: PLY files (ascii and binary) read right and converted to OBJ files PyBullet
draws with their texture or vertex colours, the BOP / YCB / Google Scanned Objects folder
layouts, the unit and ``fit`` scales, and bad files stopping ``amodal generate`` with one line."""
from __future__ import annotations

import json
import struct

import cv2
import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import cache_dir  # noqa: F401

import manifests
from amodal.cli import main
from datagen.assets import FIT_EXTENT, Library
from datagen.compose import SceneRanges, compose
from datagen.mesh_files import read_ply
from datagen.pipeline import rebuild_world

SIZE_MM = np.array([100.0, 80.0, 50.0])
CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64) * SIZE_MM / 2
QUADS = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]  # outward
TRIANGLES = [t for a, b, c, d in QUADS for t in ([a, b, c], [a, c, d])]
UVS = np.c_[np.arange(8) / 8, 1 - np.arange(8) / 4 % 1]  # exact in float32 and in ascii
PLY_TYPES = {"f": "float", "B": "uchar"}


def write_ply(path, fmt="ascii", faces=TRIANGLES, uvs=None, colors=None, texture=None, vertices=CORNERS):
    """A PLY file of ``vertices`` (x y z [texture_u texture_v] [red green blue]) and ``faces``."""
    columns = [("f", n, vertices[:, k]) for k, n in enumerate("xyz")]
    columns += [] if uvs is None else [("f", n, uvs[:, k]) for k, n in enumerate(("texture_u", "texture_v"))]
    columns += [] if colors is None else [("B", n, colors[:, k]) for k, n in enumerate(("red", "green", "blue"))]
    header = ["ply", f"format {fmt} 1.0"] + ([f"comment TextureFile {texture}"] if texture else [])
    header += [f"element vertex {len(vertices)}"] + [f"property {PLY_TYPES[t]} {n}" for t, n, _ in columns]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    body = b""
    if fmt == "ascii":
        rows = [" ".join(f"{c[2][i]:g}" for c in columns) for i in range(len(vertices))]
        body = "\n".join(rows + [" ".join(map(str, [len(f), *f])) for f in faces]).encode() + b"\n"
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        for i in range(len(vertices)):
            body += struct.pack(order + "".join(t for t, _, _ in columns), *[c[2][i] for c in columns])
        for f in faces:
            body += struct.pack(f"{order}B{len(f)}i", len(f), *f)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(("\n".join(header) + "\n").encode() + body)
    return path


def write_png(path, bgr):
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.full((4, 4, 3), bgr, dtype=np.uint8))


def write_obj(path, mtl=None):
    """The box as an OBJ with one texture coordinate, using ``mtl``'s material when given."""
    lines = ([f"mtllib {mtl}", "usemtl m"] if mtl else []) + [f"v {x:g} {y:g} {z:g}" for x, y, z in CORNERS / 1000]
    lines += ["vt 0.5 0.5"] + [f"f {a + 1}/1 {b + 1}/1 {c + 1}/1" for a, b, c in TRIANGLES]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def centre_colour(obj_path, scale):
    """The RGB PyBullet's TinyRenderer draws at the centre of the mesh file seen from a corner."""
    client = pb.connect(pb.DIRECT)
    try:
        visual = pb.createVisualShape(pb.GEOM_MESH, fileName=str(obj_path), meshScale=[scale] * 3,
                                      physicsClientId=client)
        pb.createMultiBody(0, -1, visual, physicsClientId=client)
        view = pb.computeViewMatrix([0.3, 0.2, 0.25], [0, 0, 0], [0, 0, 1], physicsClientId=client)
        proj = pb.computeProjectionMatrixFOV(40, 1, 0.01, 2, physicsClientId=client)
        rgba = pb.getCameraImage(32, 32, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=client)[2]
        return np.asarray(rgba, dtype=np.uint8).reshape(32, 32, 4)[16, 16, :3]
    finally:
        pb.disconnect(client)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_formats_read_vertices_faces_and_uvs(tmp_path, fmt):
    mesh = read_ply(write_ply(tmp_path / "box.ply", fmt, uvs=UVS))
    np.testing.assert_allclose(mesh.vertices, CORNERS)
    assert mesh.faces.tolist() == TRIANGLES and mesh.faces.dtype == np.int64
    np.testing.assert_allclose(mesh.uvs, UVS, atol=1e-7)
    assert mesh.normals is None and mesh.colors is None and mesh.texture is None
    mixed = read_ply(write_ply(tmp_path / "mixed.ply", fmt, faces=QUADS[:3] + TRIANGLES[6:]))  # record by record
    assert mixed.faces.tolist() == [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1]] + TRIANGLES[6:]


def test_ply_corner_texcoords_normals_and_skipped_elements(tmp_path):
    path = tmp_path / "meshlab.ply"
    path.write_text("ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\nproperty double x\n"
                    "property double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                    "element face 1\nproperty list uchar int vertex_index\nproperty list uchar float texcoord\n"
                    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
                    "0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n"
                    "4 0 1 2 3 8 0 0 1 0 1 1 0 1\n0 2\n")
    mesh = read_ply(path)
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3]] and mesh.uvs is None
    np.testing.assert_array_equal(mesh.corner_uvs, [[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]])
    np.testing.assert_array_equal(mesh.normals, np.tile([0.0, 0.0, 1.0], (4, 1)))


def test_vertex_colours_are_baked_into_a_texture(tmp_path, cache_dir):
    colors = np.tile([[200, 30, 10]], (8, 1))
    write_ply(tmp_path / "objects" / "red_box.ply", "binary_little_endian", faces=QUADS, colors=colors)
    asset = Library(cache_dir, tmp_path / "objects").resolve("user/red_box.ply")
    assert asset.path.suffix == ".obj" and asset.path.parent.parent.parent.name == "user_meshes"
    assert (asset.path.parent / "mesh.mtl").read_text().splitlines()[-1] == "map_Kd colours.png"
    texels = cv2.imread(str(asset.path.parent / "colours.png"))[..., ::-1].reshape(-1, 3)
    assert (texels[:12] == [200, 30, 10]).all() and len(texels) == 16  # 12 triangles, one texel each
    r, g, b = centre_colour(asset.path, 0.001).astype(int)
    assert r > 100 and r > 3 * g and r > 3 * b


def test_bop_folder_is_millimetres_and_keeps_its_texture(tmp_path, cache_dir):
    root = tmp_path / "bop"
    write_ply(root / "models" / "obj_000001.ply", uvs=np.full((8, 2), 0.5), texture="obj_000001.png")
    write_png(root / "models" / "obj_000001.png", (20, 200, 20))
    (root / "models" / "models_info.json").write_text(json.dumps({"1": {"diameter": 137.5}}))
    write_ply(root / "models_eval" / "obj_000001.ply")  # another version of the same model: not an asset
    lib = Library(cache_dir, root)
    assert lib.user == {"obj_000001": ["models/obj_000001.ply"]} and lib.bop
    assert Library(cache_dir, root / "models").bop, "DIR may be the models folder itself"
    asset = lib.resolve("user/models/obj_000001.ply")
    r, g, b = centre_colour(asset.path, 0.001).astype(int)
    assert g > 100 and g > 3 * r and g > 3 * b, "the PLY's texture is drawn"

    out = tmp_path / "ds"
    assert main(["generate", "--out", str(out), "--objects", str(root), "--scenes", "1", "--views", "1",
                 "--width", "64", "--height", "48", "--objects-per-scene", "1:1", "--foam-depth", "0:0",
                 "--cache", str(cache_dir)]) == 0
    meta = manifests.load(out)[0].meta
    placed = meta["scene"]["objects"][0]
    assert placed["mesh_id"] == "user/models/obj_000001.ply" and placed["scale"] == [0.001] * 3
    client = pb.connect(pb.DIRECT)
    try:
        _, world = rebuild_world(meta, client, lib, foam=False)
        pb.resetBasePositionAndOrientation(world.objects[0], [0, 0, 1], [0, 0, 0, 1], physicsClientId=client)
        lo, hi = pb.getAABB(world.objects[0], physicsClientId=client)
    finally:
        pb.disconnect(client)
    np.testing.assert_allclose(np.subtract(hi, lo), SIZE_MM / 1000, atol=0.005)  # AABBs have a 2 mm margin


def test_ycb_and_google_scanned_objects_layouts(tmp_path, cache_dir):
    can = tmp_path / "002_master_chef_can"
    write_obj(can / "google_16k" / "textured.obj", "textured.mtl")
    (can / "google_16k" / "textured.mtl").write_text("newmtl m\nmap_Kd texture_map.png\n")
    write_png(can / "google_16k" / "texture_map.png", (0, 0, 255))
    write_ply(can / "google_16k" / "nontextured.ply")
    write_obj(can / "google_64k" / "textured.obj")
    write_obj(can / "tsdf" / "textured.obj")
    write_obj(tmp_path / "003_cracker_box" / "tsdf" / "textured.obj")
    sponge = tmp_path / "Sponge"
    write_obj(sponge / "meshes" / "model.obj", "model.mtl")
    (sponge / "meshes" / "model.mtl").write_text("newmtl m\nKd 0.8 0.8 0.8\nmap_Kd texture.png\n")
    write_png(sponge / "materials" / "textures" / "texture.png", (255, 0, 0))
    lib = Library(cache_dir, tmp_path)
    assert lib.user == {"002_master_chef_can": ["002_master_chef_can/google_16k/textured.obj"],
                        "003_cracker_box": ["003_cracker_box/tsdf/textured.obj"],
                        "Sponge": ["Sponge/meshes/model.obj"]} and not lib.bop
    can_asset = lib.resolve("user/002_master_chef_can/google_16k/textured.obj")
    assert can_asset.path == can / "google_16k" / "textured.obj", "an OBJ whose texture is in place is used as is"
    sponge_asset = lib.resolve("user/Sponge/meshes/model.obj")
    assert sponge_asset.path.is_relative_to(cache_dir), "copied beside its texture"
    assert tuple(centre_colour(sponge_asset.path, 1.0).astype(int) > 100) == (False, False, True)


def test_scales_draw_nothing_new_and_fit_bounds_the_largest_extent(tmp_path, cache_dir):
    write_obj(tmp_path / "crate.obj")
    write_ply(tmp_path / "huge.ply", vertices=CORNERS * 20)  # 2,000 units long
    lib = Library(cache_dir, tmp_path)
    scenes = {mode: compose(7, SceneRanges(objects=(6, 6), classes=("crate", "huge"), objects_scale=mode), lib)
              for mode in ("auto", "m", "mm", "fit")}
    assert [o.scale for o in scenes["auto"].objects] == [o.scale for o in scenes["m"].objects] == [[1.0] * 3] * 6
    assert [o.scale for o in scenes["mm"].objects] == [[0.001] * 3] * 6
    assert [o.position for o in scenes["mm"].objects] == [o.position for o in scenes["m"].objects]
    sized = compose(7, SceneRanges(objects=(6, 6), classes=("crate", "huge"), object_size=(2.0, 2.0)), lib)
    assert sized.to_dict() == scenes["auto"].to_dict(), "--object-size leaves user meshes to --objects-scale"
    extents = [o.scale[0] * {"crate": 0.1, "huge": 2000.0}[o.category] for o in scenes["fit"].objects]
    assert all(FIT_EXTENT[0] <= e <= FIT_EXTENT[1] for e in extents) and len(set(extents)) == 6
    assert {o.category for o in scenes["fit"].objects} == {"crate", "huge"}
    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "arm.urdf").write_text(
        "<robot name='arm'><link name='base'><inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' "
        "iyz='0' izz='1'/></inertial><collision><geometry><box size='0.3 0.1 0.1'/></geometry></collision></link>"
        "</robot>")
    urdf = Library(cache_dir, tmp_path).resolve("user/robot/arm.urdf")
    assert Library(cache_dir, tmp_path).largest_extent(urdf) == pytest.approx(0.3, abs=0.005)  # + PyBullet's margin


def _bad_folders(root):
    (root / "garbage").mkdir(parents=True)
    (root / "garbage" / "noise.ply").write_bytes(np.random.default_rng(0).bytes(300))
    write_ply(root / "no_faces" / "points.ply", faces=[])
    (root / "flat").mkdir()
    (root / "flat" / "cloud.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    write_ply(root / "untextured" / "box.ply", uvs=UVS, texture="gone.png")
    write_obj(root / "obj_texture" / "box.obj", "box.mtl")
    (root / "obj_texture" / "box.mtl").write_text("newmtl m\nmap_Kd -s 1 1 1 missing.jpg\n")
    return {"garbage": ("noise.ply", "not a PLY mesh"), "no_faces": ("points.ply", "PLY without faces"),
            "flat": ("cloud.obj", "OBJ without faces"),
            "untextured": ("box.ply", "texture gone.png (comment TextureFile) not found"),
            "obj_texture": ("box.mtl", "texture missing.jpg (map_Kd) not found")}


def test_bad_meshes_stop_generate_with_one_line_and_no_output(tmp_path, cache_dir, capsys):
    for folder, (name, problem) in _bad_folders(tmp_path / "objects").items():
        out = tmp_path / f"out_{folder}"
        assert main(["generate", "--out", str(out), "--objects", str(tmp_path / "objects" / folder),
                     "--scenes", "1", "--cache", str(cache_dir)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("amodal: error: ") and "\n" not in err, err
        assert f"{folder}/{name}: {problem}" in err, err
        assert not out.exists() or not any(out.iterdir())
