"""``amodal generate --out DIR``: synthetic foam scenes with amodal ground truth (``datagen``).

Runs as a sharded job (``manifests.jobs``): the output is the same for any ``--workers``, a
killed run resumes when the same command is run again, and ``--shard I/N`` makes the I-th of N
slices for a cluster job array (join them with ``amodal manifest merge``).
"""
from __future__ import annotations

import argparse

from amodal.commands.options import SHARD_HELP, add_workers, job_slice, on_off, value_range, written
from datagen.assets import OBJECT_SCALES, POOLS
from datagen.config import DEPTH_NOISE, GenerateConfig
from datagen.render.registry import RENDERERS, RendererEntry


def span(pair: tuple[float, float], scale: float = 1.0) -> str:
    """A default range as the options write it: ``3:15``, ``0.45:1.3`` (``scale``: a unit change)."""
    return ":".join(f"{v * scale:g}" for v in pair)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``generate``; every default is :class:`datagen.config.GenerateConfig`'s."""
    d = GenerateConfig()
    p = sub.add_parser("generate", help="generate foam-buried PyBullet scenes with amodal ground truth",
                       description="Drop objects on a table or into a bin with PyBullet, bury them in "
                                   "5-6 mm foam spheres lying in heaps and drifts, and render several "
                                   "views per scene with RGB, metric depth, visible and amodal masks "
                                   "and full provenance (unified format). Deterministic for a seed, "
                                   "for any --workers; resumable.")
    p.add_argument("--out", required=True, help="output folder (manifest.json and shards/); rerun the "
                                                "same command on it to resume")
    p.add_argument("--scenes", type=int, default=d.scenes, help=f"number of scenes (default {d.scenes})")
    p.add_argument("--views", type=int, default=d.views,
                   help=f"images per scene, from random viewpoints (default {d.views})")
    p.add_argument("--setup", choices=("tabletop", "bin", "mixed"), default=d.setup,
                   help=f"textured table plane, a tray, or either at random per scene (default {d.setup})")
    p.add_argument("--objects-per-scene", type=value_range(int), default=d.objects_per_scene, metavar="MIN:MAX",
                   help="objects dropped per scene, drawn uniformly in MIN..MAX, at most 40 "
                        f"(default {span(d.objects_per_scene)})")
    p.add_argument("--foam-depth", type=value_range(float), default=tuple(v * 100 for v in d.foam_depth),
                   metavar="MIN:MAX",
                   help="mean foam fill depth in CENTIMETRES, drawn uniformly per scene; the foam lies "
                        f"in heaps and drifts around that mean (default {span(d.foam_depth, 100)}; 0:0 = no "
                        "foam); with "
                        "--foam-cover, how deep the foam lies over the top of the buried part")
    p.add_argument("--foam-cover", type=value_range(float), default=d.foam_cover, metavar="MIN:MAX",
                   help="the LAC-Net paper's single-object set-up: instead of random heaps, a mound of foam "
                        "buries this share of the objects' footprint from one end (along their long axis), "
                        "drawn uniformly per scene, e.g. 0.3:0.7 (default: heaped foam)")
    p.add_argument("--foam-settle", type=on_off, metavar="{on,off}", default=d.foam_settle,
                   help="on (default): after the foam is placed on its surface, a short physics pass lets the "
                        "spheres on objects or over nothing settle (roll off round tops, fall into place; those "
                        "that end up hidden in the heap are dropped); off: the foam as placed (recorded as the "
                        "foam's placement, 2 or 1)")
    p.add_argument("--classes", nargs="+", default=None, metavar="CLASS",
                   help="object classes to draw from: the 14 paper classes (stick box balloon hammer cup "
                        "banana bottle bowl mug telephone knife mouse screwdriver drill), the pybullet_data "
                        "classes (duck teddy pybullet_mug blob), classes of --objects, or the groups paper, "
                        "pybullet, user (default: paper, or user when --objects is given)")
    p.add_argument("--objects", default=None, metavar="DIR",
                   help="folder of extra OBJ, PLY or URDF models; the class of a model is its first sub-folder "
                        "below DIR, or its file name. Recognised layouts: YCB (DIR/002_master_chef_can/google_16k/"
                        "textured.obj; one mesh per object, google_16k first), Google Scanned Objects (DIR/NAME/"
                        "meshes/model.obj, texture in DIR/NAME/materials/textures), BOP (DIR/models/obj_000001.ply "
                        "or DIR the models folder: class obj_000001, millimetres). Every mesh is checked before "
                        "anything is written; PLY files are converted to OBJ files in the --cache folder")
    p.add_argument("--instances", choices=POOLS, default=d.instances,
                   help=f"which object instances scenes draw from (default {d.instances}): all, seen (the first three "
                        "quarters of each class's meshes), unseen (the last quarter, at least one mesh of a "
                        "class with two or more) or mixed (each object from seen or unseen at random); "
                        "train on seen and hold out unseen or mixed to test on objects no training scene has; "
                        "each object records its pool and 'amodal eval' reports seen and unseen apart")
    p.add_argument("--seed", type=int, default=d.seed, help=f"random seed of the whole dataset (default {d.seed})")
    add_workers(p)
    p.add_argument("--shard", type=job_slice, default=None, metavar="I/N|slurm",
                   help=SHARD_HELP)
    p.add_argument("--width", type=int, default=d.width, help=f"image width in pixels (default {d.width})")
    p.add_argument("--height", type=int, default=d.height, help=f"image height in pixels (default {d.height})")
    p.add_argument("--depth-noise", choices=DEPTH_NOISE, default=d.depth_noise,
                   help="none = exact depth (float32 metres); d435 = an Intel RealSense D435's depth: noise "
                        "growing with the square of the distance (0.9 mm rms at 0.5 m, 3.7 mm at 1 m), 1 mm steps, "
                        "and missing depth where the second imager's view is occluded beside depth edges, on "
                        "surfaces seen at grazing angles, on dark surfaces and out of range (typically under "
                        "10%% missing); realsense = the older model: noise, 1 mm steps and a fixed 20-30%% of "
                        "missing pixels at edges, shadows and holes, as in Kinect-like frames (default "
                        f"{d.depth_noise})")
    p.add_argument("--min-visible-px", type=int, default=d.min_visible_px,
                   help="objects with fewer visible pixels are not instances of an image; they stay in "
                        f"its provenance (default {d.min_visible_px})")
    p.add_argument("--val-fraction", type=float, default=d.val_fraction,
                   help=f"share of scenes (all their views) put in split val, the rest in train (default "
                        f"{d.val_fraction:g})")
    p.add_argument("--shard-scenes", type=int, default=d.shard_scenes,
                   help=f"scenes per output shard (default {d.shard_scenes}); a resumed run keeps finished shards")
    p.add_argument("--renderer", choices=RENDERERS.names(), default=d.renderer,
                   help=f"what draws the images (default {d.renderer}): "
                        + "; ".join(renderer_help(name, entry) for name, entry in RENDERERS.items()))
    p.add_argument("--samples", type=int, default=d.samples,
                   help=f"--renderer blender: paths per pixel (default {d.samples})")
    p.add_argument("--denoise", action="store_true",
                   help="--renderer blender: denoise the colour image with OpenImageDenoise")
    p.add_argument("--elevation", type=value_range(float), default=d.elevation, metavar="LO:HI",
                   help="camera elevation above the table in degrees, drawn uniformly per view, 0 < LO <= HI <= 90 "
                        f"(default {span(d.elevation)}: real tabletop captures look from about 27-49 degrees, "
                        "0.33-0.70 m above "
                        "the table, bin-picking cameras from above)")
    p.add_argument("--distance", type=value_range(float), default=d.distance, metavar="LO:HI",
                   help="camera distance from its look-at point in metres, drawn uniformly per view, 0.1 <= LO <= HI "
                        "<= 3.5; the look-at point is drawn uniformly over the objects' drop area (default "
                        f"{span(d.distance)})")
    p.add_argument("--camera", default=d.camera, metavar="d435|kinect|FX,FY,CX,CY",
                   help="intrinsics: d435 = around an Intel RealSense D435 colour stream (fx = fy = 600-625 px "
                        "at 640 wide, principal point near the centre, drawn per view); kinect = fx = fy = 525, "
                        "cx = 319.5, cy = 239.5 at 640x480 (OSD, OCID); both scaled to --width x --height; or "
                        f"FX,FY,CX,CY in pixels of the --width x --height image (default {d.camera})")
    p.add_argument("--room", type=on_off, metavar="{on,off}", default=d.room,
                   help="on (default): a finite table of random size on a floor in a room with walls (beyond "
                        "the farthest camera of --distance/--elevation and, where they can be, within its 4 m "
                        "far plane) and unlabelled background boxes, textured from wood, parquet, laminate, "
                        "painted wall, carpet, tile and concrete families; off: the 3 x 3 m support plane alone")
    p.add_argument("--object-textures", type=float, default=d.object_textures, metavar="P",
                   help="share of the generated (parametric) objects given a procedural print texture "
                        "(stripes, blocks, noise, dots, printed labels with lettering and a logo; several "
                        "colours each) multiplied by their colour; the rest keep one plain colour (default "
                        f"{d.object_textures:g}; 0 = plain colours)")
    p.add_argument("--packaging", type=float, default=d.packaging, metavar="P",
                   help="share of those print textures that are packaging in its own colours instead of "
                        "being multiplied by the object's colour: a full-bleed ink with large fields of other "
                        "inks across the faces, a name, a badge and lettering; such an object is named from "
                        f"its dominant ink (default {d.packaging:g}; 0 = every print on the object's colour)")
    p.add_argument("--neutral-objects", type=float, default=d.neutral_objects, metavar="P",
                   help="share of the recoloured objects given a near-neutral colour instead of a hue: white, "
                        "grey or black (nearly no saturation, any lightness), as much real packaging, crockery "
                        f"and plastic is; drawn from a stream of its own (default {d.neutral_objects:g}; 0 = every "
                        "object a hue)")
    p.add_argument("--object-size", type=value_range(float), default=d.object_size, metavar="LO:HI",
                   help="factor on the dimensions of the built-in objects (the parametric classes and the "
                        "pybullet_data models; not --objects meshes, which --objects-scale sizes), drawn uniformly "
                        "per object from a stream of its own (default "
                        f"{span(d.object_size)}: the classes' own size ranges); real packaging is often larger "
                        "than the classes' ranges (docs/REAL_FRAMES.md)")
    p.add_argument("--materials", type=on_off, metavar="{on,off}", default=d.materials,
                   help="on (default): per-object roughness, specular strength and 15%% metallic objects, "
                        "recorded with each object and used by --renderer blender (the pybullet renderer has "
                        "one highlight for all surfaces); off: none recorded, Blender draws them from the "
                        "scene as before")
    p.add_argument("--rgb-effects", type=on_off, metavar="{on,off}", default=d.rgb_effects,
                   help="on (default): after rendering, a camera's effects on the colour image, each drawn per "
                        "image and recorded in its provenance: sensor noise, slight blur, exposure and "
                        "white-balance shifts, JPEG compression at a random quality; off: RGB as rendered")
    p.add_argument("--objects-scale", choices=OBJECT_SCALES, default=d.objects_scale,
                   help=f"unit of the --objects meshes (default {d.objects_scale}): auto (mm for a BOP models "
                        "folder, m otherwise), "
                        "m (as is: YCB, Google Scanned Objects), mm (x 0.001), or fit: each object scaled "
                        "uniformly so that its largest extent is drawn in 6-25 cm; recorded as each object's scale")
    p.add_argument("--cache", default=None, metavar="DIR",
                   help="where generated meshes and textures are kept (default $AMODAL_CACHE or ~/.cache/amodal)")
    p.set_defaults(func=run)


def renderer_help(name: str, entry: RendererEntry) -> str:
    """``NAME = HELP (needs: pip install ".[EXTRA]")`` of one renderer, escaped for argparse."""
    needs = f' (needs: pip install ".[{entry.extra}]")' if entry.extra else ""
    return f"{name} = {entry.help}{needs}".replace("%", "%%")


def config_of(args: argparse.Namespace) -> GenerateConfig:
    """The generator's settings the parsed ``generate`` options give (``--foam-depth`` from cm to m)."""
    return GenerateConfig(scenes=args.scenes, views=args.views, setup=args.setup,
                          objects_per_scene=args.objects_per_scene,
                          foam_depth=(args.foam_depth[0] / 100, args.foam_depth[1] / 100),
                          foam_cover=args.foam_cover, foam_settle=args.foam_settle,
                          classes=args.classes or [], instances=args.instances, seed=args.seed, width=args.width,
                          height=args.height,
                          objects_dir=args.objects, cache_dir=args.cache, depth_noise=args.depth_noise,
                          min_visible_px=args.min_visible_px, val_fraction=args.val_fraction,
                          shard_scenes=args.shard_scenes,
                          renderer=args.renderer, samples=args.samples, denoise=args.denoise,
                          elevation=args.elevation, distance=args.distance, camera=args.camera,
                          room=args.room, object_textures=args.object_textures, packaging=args.packaging,
                          materials=args.materials,
                          rgb_effects=args.rgb_effects, objects_scale=args.objects_scale,
                          neutral_objects=args.neutral_objects, object_size=args.object_size)


def run(args: argparse.Namespace) -> int:
    from amodal.runtime import package_version
    from datagen.pipeline import run as generate
    path = generate(config_of(args), args.out, workers=args.workers, slice_=args.shard, version=package_version())
    print(written(path))
    return 0
