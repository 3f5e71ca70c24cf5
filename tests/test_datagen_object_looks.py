"""What objects look like: UVs on every procedural mesh (geometry unchanged, prints unmirrored), the
procedural object textures, their draw in ``compose`` (deterministic, round-tripped, off when asked)
and both renderers showing a mesh's texture through its UVs: a user OBJ whose MTL names a PNG of
four known colour quadrants, and a textured parametric object."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import cv2
import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import cache_dir, camera, connect  # noqa: F401

from datagen import shapes
from datagen.assets import Library
from datagen.builder import build_world
from datagen.colour_names import colour_name
from datagen.compose import SceneRanges, compose
from datagen.config import GenerateConfig
from datagen.meshes import UV_TILE, box, obj_text
from datagen.object_colours import ALBEDO_LIGHT, albedo_camera, albedo_colour_name, name_own_colours
from datagen.object_textures import FAMILIES, GROUND_SHARE, PRINT_FAMILIES, VARIANTS, object_texture_path
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.scene import REFERENCE_IRRADIANCE, Light, Scene, SceneObject, Setup
from manifests.errors import ConfigError, InputError

# sha256 of the "o", "v", "vn" lines and the vertex indices of the faces of parametric/<class>/000 of
# every class, as written before meshes had UVs: the same geometry, so recorded scenes rebuild as before.
GEOMETRY_SHA256 = "0506b1dba76cd28885c0687dde3b210265868f092f7fcbb215c0e2c959e92fc9"
QUADRANTS = {"top left": (220, 30, 30), "top right": (30, 200, 30), "bottom left": (30, 30, 220),
             "bottom right": (220, 30, 30)}  # RGB of the test PNG's quadrants (its top row is v = 1)
SLAB = (0.12, 0.12, 0.01)  # m: the textured user mesh, a thin box whose top face shows the whole PNG
CLASSES = ("box", "bottle", "mug", "bowl", "cup", "drill", "mouse", "banana")
# sha256 of the canonical JSON of the scenes of seeds 0-2 of ``_ranges(packaging=0.0)`` as the version
# before packaging prints composed them (``_ranges()`` then): --packaging 0 gives earlier scenes.
BEFORE_PACKAGING_SHA256 = "91ae9ded9b0004170c6f412e121abcc9b952a4cbb8da173189e377491928b84b"


def _geometry_lines(text: str) -> list[str]:
    out = []
    for line in text.splitlines():
        if line.startswith(("o ", "v ", "vn ")):
            out.append(line)
        elif line.startswith("f "):
            out.append("f " + " ".join(corner.split("/")[0] for corner in line.split()[1:]))
    return out


def test_procedural_meshes_have_uvs_and_their_geometry_unchanged(tmp_path):
    library, digest = Library(tmp_path), hashlib.sha256()
    for category in shapes.CLASSES:
        text = library.resolve(f"parametric/{category}/000").path.read_text()
        digest.update("\n".join(_geometry_lines(text)).encode())
        uvs = [line for line in text.splitlines() if line.startswith("vt ")]
        faces = [line.split()[1:] for line in text.splitlines() if line.startswith("f ")]
        assert uvs and all(len(corner.split("/")) == 3 and corner.split("/")[1] for f in faces for corner in f)
        used = {int(corner.split("/")[1]) for f in faces for corner in f}
        assert min(used) >= 1 and max(used) <= len(uvs), category
    assert digest.hexdigest() == GEOMETRY_SHA256


def _mirrored_triangles(part) -> int:
    """Triangles whose texture reads mirrored from outside: (dP/du x dP/dv) against the face normal."""
    p, t = part.vertices[part.faces], part.uvs[part.uv_faces]
    edges = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], -1)
    steps = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], -1)
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    ok = (np.abs(np.linalg.det(steps)) > 1e-12) & (np.linalg.norm(normal, axis=1) > 1e-12)
    jacobian = edges[ok] @ np.linalg.inv(steps[ok])
    return int((np.einsum("fi,fi->f", np.cross(jacobian[..., 0], jacobian[..., 1]), normal[ok]) < 0).sum())


@pytest.mark.parametrize("category", shapes.CLASSES)
def test_prints_read_unmirrored_on_every_part(category):
    for part in shapes.build(category, np.random.default_rng(3)):
        assert part.uvs is not None and part.uv_faces.shape == part.faces.shape
        assert _mirrored_triangles(part) == 0


def test_box_uvs_are_metric_and_centred():
    part = box([0.10, 0.06, 0.04])
    top = part.normals[:, 2] > 0.5
    uv = part.uvs[np.unique(part.uv_faces[np.isin(part.faces, np.flatnonzero(top)).all(axis=1)])]
    assert np.allclose(uv.min(axis=0), 0.5 - np.array([0.05, 0.03]) / UV_TILE)
    assert np.allclose(uv.max(axis=0), 0.5 + np.array([0.05, 0.03]) / UV_TILE)


def test_object_textures_are_fixed_by_their_names_and_mostly_ground(tmp_path):
    for family in FAMILIES:
        for variant in range(0, VARIANTS, 8):
            rgb = cv2.imread(str(object_texture_path(f"{family}/{variant:02d}", tmp_path / "a")))
            assert len(np.unique(rgb.reshape(-1, 3) // 32, axis=0)) >= 3, (family, variant)
            if family in PRINT_FAMILIES:
                ground = rgb.min(axis=2) >= 0.9 * 255  # the near-white ground the object's colour tints
                assert ground.mean() >= GROUND_SHARE, (family, variant)
        name = f"{family}/03"
        a = object_texture_path(name, tmp_path / "a").read_bytes()
        assert a == object_texture_path(name, tmp_path / "b").read_bytes()
    assert a != object_texture_path("label/04", tmp_path / "a").read_bytes()
    for bad in ("label", "paint/01", "label/x"):
        with pytest.raises(InputError):
            object_texture_path(bad, tmp_path)


def _ranges(**overrides) -> SceneRanges:
    values = dict(setup="tabletop", objects=(8, 8), classes=CLASSES + ("duck", "blob"), foam_depth=(0.0, 0.0),
                  width=64, height=48, views=1)
    return SceneRanges(**(values | overrides))


def test_looks_are_drawn_deterministically_and_round_trip(cache_dir):
    library = Library(cache_dir)
    scenes = [compose(seed, _ranges(), library) for seed in range(6)]
    assert [s.to_dict() for s in scenes[:2]] == [compose(seed, _ranges(), library).to_dict() for seed in range(2)]
    objects = [o for s in scenes for o in s.objects]
    assert all(Scene.from_dict(s.to_dict()).to_dict() == s.to_dict() for s in scenes)
    assert all(o.texture is None for o in objects if not o.mesh_id.startswith("parametric/"))
    parametric = [o for o in objects if o.mesh_id.startswith("parametric/")]
    share = np.mean([o.texture is not None for o in parametric])
    assert 0.3 < share < 0.9 and len({o.texture.partition("/")[0] for o in parametric if o.texture}) >= 3
    assert all(set(o.material) == {"roughness", "specular", "metallic"} for o in objects)
    assert any(o.material["metallic"] > 0 for o in objects) and any(o.material["metallic"] == 0 for o in objects)


def test_packaging_prints_are_large_fields_of_several_inks(tmp_path):
    """A carton print is no near-white ground with some ink: in most of them two or more colours each
    cover a tenth of the print or more, and most of a print is not near white."""
    fields, whites = [], []
    for variant in range(VARIANTS):
        rgb = cv2.imread(str(object_texture_path(f"carton/{variant:02d}", tmp_path)))
        _, counts = np.unique(rgb.reshape(-1, 3) // 32, axis=0, return_counts=True)
        fields.append((counts >= 0.1 * counts.sum()).sum())
        whites.append((rgb.min(axis=2) >= 0.9 * 255).mean())
    assert np.mean(np.array(fields) >= 2) >= 0.75, fields
    assert np.median(whites) < 0.2, np.median(whites)


def test_packaging_objects_show_their_print_s_own_colours_and_are_named_from_it(cache_dir):
    library = Library(cache_dir)
    for seed in range(3):
        on_colour = compose(seed, _ranges(object_textures=1.0, packaging=0.5, classes=CLASSES), library)
        packaged = compose(seed, _ranges(object_textures=1.0, packaging=1.0, classes=CLASSES), library)
        assert all(o.texture.startswith("carton/") and o.color is None and o.color_name is None
                   for o in packaged.objects)
        before, after = on_colour.to_dict(), packaged.to_dict()
        for a, b in zip(before["objects"], after["objects"]):
            assert a["texture"].partition("/")[2] == b["texture"].partition("/")[2], "the same variant drawn"
            for o in (a, b):
                del o["texture"], o["color"], o["color_name"]
        assert before == after, "only the prints and the colours change"
        assert {o.color is None for o in on_colour.objects} == {True, False}
    box = next(o for o in packaged.objects if o.category == "box")
    scene = _on_table(SceneObject(**{**box.__dict__, "position": [0.0, 0.0, 0.05]}))
    client = connect()
    try:
        renderer = PyBulletRenderer(build_world(scene, client, library))
        name_own_colours(scene, renderer)
        assert scene.objects[0].color_name == albedo_colour_name(renderer, 0) is not None, "named from its albedo"
    finally:
        pb.disconnect(client)
    own, mask = _albedo(scene, library)
    white, _ = _albedo(_on_table(SceneObject(**{**scene.objects[0].__dict__, "color": [1.0, 1.0, 1.0, 1.0]})), library)
    tinted, _ = _albedo(_on_table(SceneObject(**{**scene.objects[0].__dict__, "color": [0.9, 0.6, 0.2, 1.0]})), library)
    assert mask.sum() > 100 and len(np.unique(own[mask] // 32, axis=0)) >= 2
    assert np.array_equal(own, white) and not np.array_equal(own, tinted), "the print as it is, untinted"


def test_no_packaging_composes_the_scenes_of_the_version_before_it(cache_dir):
    scenes = [compose(seed, _ranges(packaging=0.0), Library(cache_dir)).to_dict() for seed in range(3)]
    assert hashlib.sha256(json.dumps(scenes, sort_keys=True).encode()).hexdigest() == BEFORE_PACKAGING_SHA256


def test_an_object_size_factor_scales_the_built_in_objects_and_nothing_else(cache_dir):
    library, seen = Library(cache_dir), set()
    for seed in range(3):
        plain = compose(seed, _ranges(), library).to_dict()
        fixed = compose(seed, _ranges(object_size=(1.5, 1.5)), library).to_dict()
        drawn = compose(seed, _ranges(object_size=(1.0, 2.0)), library).to_dict()
        factors = []
        for before, big, some in zip(plain["objects"], fixed["objects"], drawn["objects"]):
            seen.add(before["mesh_id"].split("/")[0])
            assert big["scale"] == pytest.approx([1.5 * s for s in before["scale"]], rel=1e-12)
            ratios = np.array(some["scale"]) / np.array(before["scale"])
            assert np.ptp(ratios) < 1e-12 and 1.0 <= ratios[0] <= 2.0, "one factor per object, in range"
            factors.append(ratios[0])
            for o in (before, big, some):
                del o["scale"]
        assert plain == fixed == drawn, "sizes come from a stream of their own: the rest is unchanged"
        assert len(set(np.round(factors, 9))) == len(factors), "a factor drawn per object"
    assert seen == {"parametric", "pybullet_data"}
    for bad in ((0.1, 1.0), (2.0, 1.0), (1.0, 5.0)):
        with pytest.raises(ConfigError, match="object_size"):
            GenerateConfig(object_size=bad).validate()


def test_no_textures_and_no_materials_give_the_plain_objects(cache_dir):
    library = Library(cache_dir)
    for seed in range(3):
        plain = compose(seed, _ranges(object_textures=0.0, materials=False), library).to_dict()
        dressed = compose(seed, _ranges(object_textures=1.0, packaging=0.0), library).to_dict()
        assert all(o["texture"] is None and o["material"] is None for o in plain["objects"])
        assert any(o["texture"] for o in dressed["objects"])
        for scene in (plain, dressed):  # the rest of the scene is drawn from other streams: unchanged
            for o in scene["objects"]:
                del o["texture"], o["material"]
        assert plain == dressed


def test_a_share_of_neutral_objects_changes_their_colours_only(cache_dir):
    library = Library(cache_dir)
    names, recoloured, neutral, shares = set(), 0, 0, []
    for seed in range(6):
        hued = compose(seed, _ranges(neutral_objects=0.0), library).to_dict()
        toned = compose(seed, _ranges(neutral_objects=1.0), library).to_dict()
        shares.append(np.mean([o["color"] != h["color"] for o, h in
                               zip(compose(seed, _ranges(), library).to_dict()["objects"], hued["objects"])
                               if h["color"] is not None]))
        for before, after in zip(hued["objects"], toned["objects"]):
            if before["color"] is None:
                assert after["color"] is None, "a model's own colours stay"
                continue
            recoloured += 1
            r, g, b = after["color"][:3]
            assert max(r, g, b) - min(r, g, b) <= 0.12 * max(r, g, b) + 1e-9, "saturation at most 0.12"
            assert after["color_name"] == colour_name(after["color"])
            names.add(after["color_name"])
            neutral += before["color"] != after["color"]
            for o in (before, after):
                del o["color"], o["color_name"]
        assert hued == toned, "the rest of the scene comes from other streams: unchanged"
    assert recoloured and neutral == recoloured
    assert 0.15 < np.mean(shares) < 0.55, f"the default share (0.35) of neutral objects, got {np.mean(shares):.2f}"
    assert {"white", "black"} <= names, f"whites to blacks, got {sorted(names)}"
    with pytest.raises(ConfigError, match="neutral_objects"):
        GenerateConfig(neutral_objects=1.5).validate()


def _albedo(scene: Scene, library: Library, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Object ``index`` of ``scene`` drawn alone from above at its true colours: (rgb, mask)."""
    client = connect()
    try:
        renderer = PyBulletRenderer(build_world(scene, client, library))
        body = renderer.world.objects[index]
        shot = renderer.view.draw(albedo_camera(renderer.bounds(index)), only=[body], lighting=ALBEDO_LIGHT)
        return shot.rgba[..., :3], shot.bodies == body
    finally:
        pb.disconnect(client)


def _on_table(obj: SceneObject) -> Scene:
    return Scene(setup=Setup(kind="tabletop", texture="wood/01", plane_color=[1.0, 1.0, 1.0, 1.0]), objects=[obj])


def test_a_textured_parametric_object_shows_several_colours(cache_dir):
    library = Library(cache_dir)
    plain = SceneObject(mesh_id="parametric/box/001", category="box", scale=[1.0] * 3, color=[0.9, 0.6, 0.2, 1.0],
                        position=[0.0, 0.0, 0.05], orientation=[0.0, 0.0, 0.0, 1.0])
    counts = []
    for texture in (None, "label/05", "stripes/02", "blocks/07"):
        rgb, mask = _albedo(_on_table(SceneObject(**{**plain.__dict__, "texture": texture})), library)
        colours, n = np.unique(rgb[mask] // 24, axis=0, return_counts=True)
        counts.append(int((n >= 0.01 * mask.sum()).sum()))
    assert counts[0] == 1 and min(counts[1:]) >= 3, counts


def test_textured_objects_keep_the_colour_name_of_their_colour(cache_dir):
    """The renderers multiply a print by the object's colour; its near-white ground dominates, so
    the object's albedo (what :mod:`datagen.object_colours` names) has the name of its colour."""
    library = Library(cache_dir)
    scenes = [compose(seed, _ranges(object_textures=1.0, packaging=0.0, classes=CLASSES), library) for seed in range(3)]
    client = connect()
    agree = []
    try:
        for scene in scenes:
            renderer = PyBulletRenderer(build_world(scene, client, library))
            agree += [albedo_colour_name(renderer, k) == colour_name(o.color) for k, o in enumerate(scene.objects)]
            pb.resetSimulation(physicsClientId=client)
    finally:
        pb.disconnect(client)
    assert len(agree) == 24 and np.mean(agree) >= 0.85, np.mean(agree)


@pytest.fixture(scope="module")
def printed_slab(tmp_path_factory) -> Path:
    """A folder with ``slab.obj``: a thin box whose top face's UVs span 0..1, its MTL naming
    ``quadrants.png`` (the four colours of ``QUADRANTS``)."""
    root = tmp_path_factory.mktemp("printed")
    png = np.zeros((32, 32, 3), np.uint8)
    png[:16, :16], png[:16, 16:] = QUADRANTS["top left"], QUADRANTS["top right"]
    png[16:, :16], png[16:, 16:] = QUADRANTS["bottom left"], QUADRANTS["bottom right"]
    cv2.imwrite(str(root / "quadrants.png"), cv2.cvtColor(png, cv2.COLOR_RGB2BGR))
    (root / "slab.mtl").write_text("newmtl printed\nKd 1 1 1\nmap_Kd quadrants.png\n")
    part = box(SLAB)
    part.uvs = (part.uvs - 0.5) * UV_TILE / SLAB[0] + 0.5  # the top face spans the whole image
    (root / "slab.obj").write_text("mtllib slab.mtl\nusemtl printed\n" + obj_text([part]))
    return root


def _slab_scene(root: Path, cache: Path) -> tuple[Scene, Library]:
    obj = SceneObject(mesh_id="user/slab.obj", category="slab", scale=[1.0] * 3, color=None,
                      position=[0.0, 0.0, SLAB[2] / 2], orientation=[0.0, 0.0, 0.0, 1.0])
    scene = _on_table(obj)
    scene.cameras = [camera([0.0, 0.0, 0.3], [0.0, 0.0, 0.0], width=64, height=48, focal=100.0)]
    scene.lights = [Light(direction=[0.0, 0.0, 1.0], color=[1.0, 1.0, 1.0], irradiance=0.5 * REFERENCE_IRRADIANCE,
                          sky_irradiance=0.6 * REFERENCE_IRRADIANCE, angle=30.0)]
    return scene, Library(cache, root)


# Pixels of the 64 x 48 view from 0.3 m above (focal 100 px): the slab spans 40 px; image up is +y.
PATCHES = {"top left": (14, 22), "top right": (14, 42), "bottom left": (34, 22), "bottom right": (34, 42)}


def _strongest(rgb: np.ndarray, where: tuple[int, int]) -> int:
    y, x = where
    return int(np.argmax(rgb[y - 2:y + 3, x - 2:x + 3].reshape(-1, 3).mean(axis=0)))


def test_pybullet_shows_a_user_meshs_texture_and_keeps_it_when_hiding(printed_slab, cache_dir):
    scene, library = _slab_scene(printed_slab, cache_dir)
    client = connect()
    try:
        renderer = PyBulletRenderer(build_world(scene, client, library))
        view = renderer.view
        flat = view.draw(scene.cameras[0], lighting=ALBEDO_LIGHT).rgba[..., :3]
        view.draw(scene.cameras[0], only=renderer.world.support)  # hides the slab (alpha 0)
        again = view.draw(scene.cameras[0], lighting=ALBEDO_LIGHT).rgba[..., :3]
    finally:
        pb.disconnect(client)
    for quadrant, (y, x) in PATCHES.items():
        assert np.abs(flat[y, x].astype(int) - QUADRANTS[quadrant]).max() <= 2, quadrant
    assert np.array_equal(flat, again)


def test_blender_shows_a_user_meshs_texture_untinted(printed_slab, cache_dir):
    pytest.importorskip("bpy")
    import bpy

    from datagen.render.blender_render import BlenderConfig, BlenderRenderer
    scene, library = _slab_scene(printed_slab, cache_dir)
    renderer = BlenderRenderer(scene, library, BlenderConfig(samples=4))
    rgb = renderer.render(scene.cameras[0], scene.lights[0]).rgb
    for quadrant, where in PATCHES.items():
        assert _strongest(rgb, where) == int(np.argmax(QUADRANTS[quadrant])), quadrant
    tint = next(n for n in bpy.data.materials["object0_0"].node_tree.nodes if n.type == "MIX")
    assert list(tint.inputs["B"].default_value)[:3] == [1.0, 1.0, 1.0]  # the file's colours, not greyed


def test_blender_prints_a_procedural_texture_with_the_objects_material(cache_dir):
    pytest.importorskip("bpy")
    import bpy

    from datagen.render.blender_render import BlenderConfig, BlenderRenderer
    library = Library(cache_dir)
    material = {"roughness": 0.3, "specular": 0.7, "metallic": 0.9}
    obj = SceneObject(mesh_id="parametric/box/001", category="box", scale=[1.0] * 3, color=[0.9, 0.6, 0.2, 1.0],
                      position=[0.0, 0.0, 0.05], orientation=[0.0, 0.0, 0.0, 1.0], texture="label/05",
                      material=material)
    BlenderRenderer(_on_table(obj), library, BlenderConfig(samples=1))
    nodes = bpy.data.materials["object0_0"].node_tree.nodes
    bsdf = nodes["Principled BSDF"]
    assert [bsdf.inputs[k].default_value for k in ("Roughness", "Specular IOR Level", "Metallic")] == \
        pytest.approx([0.3, 0.7, 0.9])
    image = next(n.image for n in nodes if n.type == "TEX_IMAGE")
    assert Path(image.filepath) == object_texture_path("label/05", library.cache_dir)


def test_blender_shows_a_packaging_print_in_its_own_colours(cache_dir):
    pytest.importorskip("bpy")
    import bpy

    from datagen.render.blender_render import BlenderConfig, BlenderRenderer
    obj = SceneObject(mesh_id="parametric/box/001", category="box", scale=[1.0] * 3, color=None,
                      position=[0.0, 0.0, 0.05], orientation=[0.0, 0.0, 0.0, 1.0], texture="carton/05")
    library = Library(cache_dir)
    BlenderRenderer(_on_table(obj), library, BlenderConfig(samples=1))
    nodes = bpy.data.materials["object0_0"].node_tree.nodes
    assert next(n.image for n in nodes if n.type == "TEX_IMAGE").filepath == str(
        object_texture_path("carton/05", library.cache_dir))
    assert list(next(n for n in nodes if n.type == "MIX").inputs["B"].default_value) == [1.0] * 4, "no tint"


def test_the_shares_of_textured_and_packaging_objects_are_checked():
    with pytest.raises(ConfigError, match="object_textures"):
        GenerateConfig(object_textures=1.5).validate()
    with pytest.raises(ConfigError, match="packaging"):
        GenerateConfig(packaging=-0.1).validate()
