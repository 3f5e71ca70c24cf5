"""Building a :class:`datagen.scene.Scene` in Blender's current file (``bpy``): geometry,
physically based materials, lights and sky. Imported only after :func:`blender_render.require_bpy`.

Geometry is the same as PyBullet's: the same OBJ files at the same poses (imported with z up and
no axis change, the way PyBullet reads them), the support plane (or the room's surfaces,
:func:`datagen.room.room_parts`) and bin, the foam filler surface and the foam spheres. The
spheres are one vertex cloud whose geometry-nodes modifier instances a single sphere mesh
(PyBullet's own foam icosahedron, smooth-shaded) on every vertex, scaled by the vertex's
``radius`` attribute, so 10,000 spheres cost one 12-vertex mesh;
``instance_foam=False`` realises the instances into one mesh of copies (the baseline of
``benchmarks/render.py``). Colours are sRGB 0..1 in the scene and converted to Blender's linear
values. Object ``k`` gets ``pass_index = k + 1``; everything else 0.

Light: a sun and a physical (Nishita) sky per view from the view's :class:`~datagen.scene.Light`
(the sun's direction, colour, irradiance and disc angle; the sky's strength from the sky
irradiance), plus per scene up to two area lamps (so one to three lights besides the sky), each
of a colour temperature of a room's lamps (:func:`datagen.colour_temperature.kelvin_to_rgb`);
every light casts shadows.
"""
from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from datagen import colour_names, meshes
from datagen.builder import FILLER_SHADE, FOAM_SHADES, PLANE_HALF, PLANE_TILES, _icosphere
from datagen.colour_temperature import draw_kelvin, kelvin_to_rgb
from datagen.compose import LAMP_KELVIN
from datagen.room import room_parts
from datagen.scene import REFERENCE_IRRADIANCE, Foam, Light, Room, Setup
from datagen.textures import texture_path

MAX_BOUNCES = 4
SKY_STRENGTH = 0.14  # Nishita sky multiplier per REFERENCE_IRRADIANCE of the view's sky irradiance
DEFAULT_COLOR = [0.7, 0.7, 0.7, 1.0]  # a visual part with no colour (and no texture) of its own
WHITE = [1.0, 1.0, 1.0, 1.0]  # a textured part with no colour of its own: the texture's colours as they are
AREA_POWER = (0.5, 6.0)  # W per area light
SKY_MAP = 256  # world importance map resolution


@dataclass
class Surface:
    """What a material is made of: sRGB colour, an optional image multiplied in, PBR values
    (``specular``: the Principled BSDF's "Specular IOR Level", 0.5 its default: a dielectric's 4 %)."""

    color: list[float]
    roughness: float
    metallic: float
    image: Path | bpy.types.Image | None = None
    bump: float = 0.0
    noise: float = 0.0
    specular: float = 0.5


@contextmanager
def quiet(fds: tuple[int, ...] = (1,)):
    """Send what Blender prints on the file descriptors ``fds`` (standard output: its render
    log) to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    null = os.open(os.devnull, os.O_WRONLY)
    for fd in fds:
        os.dup2(null, fd)
    try:
        yield
    finally:
        for fd, copy in zip(fds, saved):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)


def srgb_to_linear(color) -> list[float]:
    """sRGB 0..1 components (IEC 61966-2-1) to linear; alpha dropped."""
    return colour_names.srgb_to_linear(np.clip(np.asarray(color[:3], dtype=np.float64), 0.0, 1.0)).tolist()


def reset(threads: int) -> None:
    """Empty the current Blender file and set Cycles (CPU) with the passes the renderer reads."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = MAX_BOUNCES
    scene.cycles.caustics_reflective = scene.cycles.caustics_refractive = False
    scene.cycles.sample_clamp_indirect = 10.0
    scene.render.use_persistent_data = True
    scene.render.threads_mode = "FIXED" if threads > 0 else "AUTO"
    if threads > 0:
        scene.render.threads = threads
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform, scene.view_settings.look = "AgX", "AgX - Punchy"
    layer = scene.view_layers[0]
    layer.use_pass_z = layer.use_pass_object_index = True


def compositor() -> tuple:
    """Composite node plus the two sockets it shows: the beauty image, or the geometry image
    with depth in R and the object index in G."""
    scene = bpy.context.scene
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    layers = tree.nodes.new("CompositorNodeRLayers")
    combine = tree.nodes.new("CompositorNodeCombineColor")
    tree.links.new(layers.outputs["Depth"], combine.inputs[0])
    tree.links.new(layers.outputs["IndexOB"], combine.inputs[1])
    return tree.nodes.new("CompositorNodeComposite"), layers.outputs["Image"], combine.outputs[0]


def material(name: str, surface: Surface) -> bpy.types.Material:
    """A Principled BSDF material of ``surface`` (image x colour, optional bump and noise)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = surface.roughness
    bsdf.inputs["Metallic"].default_value = surface.metallic
    bsdf.inputs["Specular IOR Level"].default_value = surface.specular
    color = [*srgb_to_linear(surface.color), 1.0]
    if surface.image is None and not surface.noise:
        bsdf.inputs["Base Color"].default_value = color
        return mat
    mix = nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
    mix.inputs["Factor"].default_value = 1.0
    mix.inputs["B"].default_value = color
    links.new(mix.outputs["Result"], bsdf.inputs["Base Color"])
    if surface.image is not None:
        tex = nodes.new("ShaderNodeTexImage")
        tex.image = surface.image if isinstance(surface.image, bpy.types.Image) else bpy.data.images.load(
            str(surface.image), check_existing=True)
        pattern = tex.outputs["Color"]
    else:
        tex = nodes.new("ShaderNodeTexNoise")
        tex.inputs["Scale"].default_value = surface.noise
        ramp = nodes.new("ShaderNodeMapRange")
        ramp.inputs["To Min"].default_value = 0.8
        links.new(tex.outputs["Fac"], ramp.inputs["Value"])
        pattern = ramp.outputs["Result"]
    links.new(pattern, mix.inputs["A"])
    if surface.bump:
        bump = nodes.new("ShaderNodeBump")
        bump.inputs["Strength"].default_value = surface.bump
        bump.inputs["Distance"].default_value = 0.001
        links.new(pattern, bump.inputs["Height"])
        links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    return mat


def numpy_mesh(name: str, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray | None = None,
               uvs: np.ndarray | None = None) -> bpy.types.Mesh:
    """A Blender mesh of triangles, with per-vertex normals and UVs when given."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(np.asarray(vertices, dtype=np.float64).tolist(), [], np.asarray(faces).tolist())
    if uvs is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        layer.data.foreach_set("uv", np.asarray(uvs, dtype=np.float32)[np.asarray(faces).ravel()].ravel())
    mesh.update()
    if normals is not None:
        mesh.shade_smooth()
        mesh.normals_split_custom_set_from_vertices(np.asarray(normals, dtype=np.float64).tolist())
    return mesh


def add_object(name: str, data, mat=None, pass_index: int = 0) -> bpy.types.Object:
    """Link a new object showing ``data`` into the scene, with ``mat`` as an object-level material."""
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.pass_index = pass_index
    if mat is not None:
        if not obj.material_slots:
            data.materials.append(None)
        obj.material_slots[0].link = "OBJECT"
        obj.material_slots[0].material = mat
    return obj


def obj_mesh(path: Path, cache: dict) -> tuple:
    """(mesh, texture image or None) of an OBJ file read as PyBullet reads it; cached by path."""
    key = str(path)
    if key not in cache:
        with quiet((1, 2)):
            bpy.ops.wm.obj_import(filepath=key, forward_axis="Y", up_axis="Z", use_split_objects=False,
                                  validate_meshes=True)
        imported = list(bpy.context.selected_objects)
        data = imported[0].data
        images = [n.image for m in data.materials if m is not None and m.use_nodes
                  for n in m.node_tree.nodes if n.type == "TEX_IMAGE" and n.image is not None]
        for obj in imported:
            bpy.data.objects.remove(obj)
        for mat in list(data.materials):
            if mat is not None:
                bpy.data.materials.remove(mat)
        data.materials.clear()
        data.materials.append(None)
        cache[key] = (data, images[0] if images else None)
    return cache[key]


def primitive_mesh(kind: str, dimensions) -> bpy.types.Mesh:
    """A PyBullet primitive visual shape (``box`` extents, ``sphere`` radius, ``cylinder``
    length and radius) as a Blender mesh, built by :mod:`datagen.meshes`."""
    if kind == "box":
        part = meshes.box(dimensions[:3])
    elif kind == "sphere":
        part = meshes.ellipsoid([dimensions[0]] * 3)
    else:
        part = meshes.cylinder(dimensions[1], dimensions[0])
    return numpy_mesh(kind, part.vertices, part.faces, part.normals)


def add_plane(setup: Setup, image: Path, rng: np.random.Generator) -> None:
    """The textured table: the same 3 x 3 m quad and UV layout as PyBullet's, texture x colour."""
    h = PLANE_HALF
    quad = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]])
    mesh = numpy_mesh("table", quad, np.array([[0, 1, 2], [0, 2, 3]]),
                      uvs=np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) * PLANE_TILES)
    surface = Surface(setup.plane_color, float(rng.uniform(0.35, 0.9)), 0.0, image=image,
                      bump=float(rng.uniform(0.0, 0.3)))
    add_object("table", mesh, material("table", surface))


def add_room(room: Room, cache_dir: Path, rng: np.random.Generator) -> None:
    """The room's surfaces (:func:`datagen.room.room_parts`: the meshes and UVs PyBullet shows),
    each its texture x colour, matte to satin, with a faint bump where textured; shadow rays pass
    through the walls (see :mod:`datagen.room`)."""
    for part in room_parts(room):
        image = None if part.texture is None else texture_path(part.texture, cache_dir)
        surface = Surface(part.color, float(rng.uniform(0.45, 0.95)), 0.0, image=image,
                          bump=0.0 if image is None else float(rng.uniform(0.0, 0.3)))
        mesh = numpy_mesh(part.name, part.vertices, part.faces, part.normals, part.uvs)
        add_object(part.name, mesh, material(part.name, surface)).visible_shadow = part.shadow


def add_bin(setup: Setup, rng: np.random.Generator) -> None:
    """The tray's five boxes (:meth:`datagen.scene.Setup.bin_boxes`) in its plastic: the bin's
    colour with a faint noise pattern; nothing for a tabletop."""
    halves, centres = setup.bin_boxes()
    if not halves:
        return
    surface = Surface(setup.bin_color or [0.5, 0.5, 0.5, 1.0], float(rng.uniform(0.3, 0.7)), 0.0,
                      noise=float(rng.uniform(20.0, 80.0)), bump=0.1)
    mat = material("bin", surface)
    for n, (half, centre) in enumerate(zip(halves, centres)):
        box = add_object(f"bin{n}", primitive_mesh("box", [2 * h for h in half]), mat)
        box.location = centre


def add_foam(foam: Foam, instanced: bool, rng: np.random.Generator) -> None:
    """The foam spheres (instances of one sphere mesh, see the module docstring) and the filler."""
    surface = Surface(foam.color, float(rng.uniform(0.4, 0.8)), 0.0)
    mat = material("foam", surface)
    shade = mat.node_tree.nodes.new("ShaderNodeMapRange")
    shade.inputs["To Min"].default_value, shade.inputs["To Max"].default_value = min(FOAM_SHADES), max(FOAM_SHADES)
    info = mat.node_tree.nodes.new("ShaderNodeObjectInfo")
    tint = mat.node_tree.nodes.new("ShaderNodeMix")
    tint.data_type, tint.blend_type = "RGBA", "MULTIPLY"
    tint.inputs["Factor"].default_value = 1.0
    tint.inputs["B"].default_value = [*srgb_to_linear(foam.color), 1.0]
    links = mat.node_tree.links
    links.new(info.outputs["Random"], shade.inputs["Value"])
    links.new(shade.outputs["Result"], tint.inputs["A"])
    links.new(tint.outputs["Result"], mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
    spheres = foam.spheres
    cloud = bpy.data.meshes.new("foam_points")
    cloud.vertices.add(len(spheres))
    cloud.vertices.foreach_set("co", spheres[:, :3].astype(np.float32).ravel())
    cloud.attributes.new("radius", "FLOAT", "POINT").data.foreach_set("value", spheres[:, 3].astype(np.float32))
    unit_v, unit_f = _icosphere()
    sphere = bpy.data.objects.new("foam_sphere", numpy_mesh("foam_sphere", unit_v, unit_f, unit_v))
    add_object("foam", cloud).modifiers.new("spheres", "NODES").node_group = _sphere_instancer(sphere, mat, instanced)
    if foam.filler is not None and len(foam.filler[1]):
        verts, faces = foam.filler
        filler = Surface([c * FILLER_SHADE for c in foam.color[:3]], surface.roughness, 0.0)
        add_object("filler", numpy_mesh("filler", verts, faces), material("filler", filler))


def _sphere_instancer(sphere, mat, instanced: bool) -> bpy.types.GeometryNodeTree:
    """Geometry nodes: ``sphere``'s mesh with ``mat``, instanced on every point at its radius."""
    tree = bpy.data.node_groups.new("foam_spheres", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    source = nodes.new("GeometryNodeObjectInfo")
    source.inputs["Object"].default_value = sphere
    paint = nodes.new("GeometryNodeSetMaterial")
    paint.inputs["Material"].default_value = mat
    radius = nodes.new("GeometryNodeInputNamedAttribute")
    radius.data_type = "FLOAT"
    radius.inputs["Name"].default_value = "radius"
    place = nodes.new("GeometryNodeInstanceOnPoints")
    links.new(source.outputs["Geometry"], paint.inputs["Geometry"])
    links.new(paint.outputs["Geometry"], place.inputs["Instance"])
    links.new(nodes.new("NodeGroupInput").outputs[0], place.inputs["Points"])
    links.new(radius.outputs["Attribute"], place.inputs["Scale"])
    out = place.outputs["Instances"]
    if not instanced:
        realize = nodes.new("GeometryNodeRealizeInstances")
        links.new(out, realize.inputs["Geometry"])
        out = realize.outputs["Geometry"]
    links.new(out, nodes.new("NodeGroupOutput").inputs[0])
    return tree


def add_lights(rng: np.random.Generator, centre) -> tuple:
    """A sun and a physical sky (both set per view by :func:`set_light`), and zero to two random
    area lamps above ``centre``; returns the sun object and the sky's background node."""
    scene = bpy.context.scene
    sun = add_object("sun", bpy.data.lights.new("sun", "SUN"))
    for k in range(int(rng.integers(0, 3))):
        data = bpy.data.lights.new(f"area{k}", "AREA")
        data.shape, data.size = "DISK", float(rng.uniform(0.2, 1.0))
        data.energy = float(rng.uniform(*AREA_POWER))
        data.color = kelvin_to_rgb(draw_kelvin(rng, LAMP_KELVIN))
        lamp = add_object(f"area{k}", data)
        az, el, dist = rng.uniform(0, 2 * np.pi), rng.uniform(np.radians(40), np.radians(85)), rng.uniform(0.8, 1.8)
        away = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        lamp.location = np.asarray(centre) + dist * away
        lamp.rotation_mode = "QUATERNION"
        lamp.rotation_quaternion = quaternion_from_z(away)
    scene.world = bpy.data.worlds.new("sky")
    scene.world.use_nodes = True
    nodes = scene.world.node_tree.nodes
    sky = nodes.new("ShaderNodeTexSky")
    sky.sky_type, sky.sun_disc = "NISHITA", False
    sky.sun_elevation, sky.sun_rotation = rng.uniform(np.radians(10), np.radians(70)), rng.uniform(0, 2 * np.pi)
    sky.air_density, sky.dust_density = rng.uniform(0.5, 2.0), rng.uniform(0.0, 3.0)
    background = nodes["Background"]
    scene.world.node_tree.links.new(sky.outputs["Color"], background.inputs["Color"])
    scene.world.cycles.sampling_method = "MANUAL"
    scene.world.cycles.sample_map_resolution = SKY_MAP
    return sun, background


def set_light(sun, sky, light: Light) -> None:
    """Point the sun towards ``light.direction`` with its colour, irradiance (Blender's sun
    strength, W/m^2) and disc angle, and scale the sky to the light's sky irradiance."""
    d = np.asarray(light.direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = quaternion_from_z(d)
    sun.data.color = tuple(float(c) for c in light.color[:3])
    sun.data.energy = float(light.irradiance)
    sun.data.angle = float(np.radians(light.angle))
    sky.inputs["Strength"].default_value = SKY_STRENGTH * light.sky_irradiance / REFERENCE_IRRADIANCE


def quaternion_from_z(d: np.ndarray) -> tuple:
    """The shortest rotation (w, x, y, z) taking +z to unit vector ``d`` (lights shine along -z)."""
    axis = np.cross([0.0, 0.0, 1.0], d)
    s, c = np.linalg.norm(axis), float(d[2])
    if s < 1e-9:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 1.0, 0.0, 0.0)
    half = np.arctan2(s, c) / 2
    return (float(np.cos(half)), *(float(a) for a in axis / s * np.sin(half)))
