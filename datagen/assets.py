"""The object library: which meshes a scene may use, by class name, and where their files are.

Three sources, each asset named by a stable ``mesh_id`` that provenance records:

- ``parametric/<class>/<variant>``: the 14 classes of :mod:`datagen.shapes`, ``VARIANTS``
  random instances per class, generated once as OBJ files in the cache folder
  (``<cache>/meshes/<MESH_VERSION>/<class>_<variant>.obj``) and regenerated identically from the id alone.
- ``pybullet_data/<path>``: meshes shipped with PyBullet (classes ``duck``, ``teddy``,
  ``pybullet_mug`` and ``blob``, the 1,000 ``random_urdfs``).
- ``user/<path>``: OBJ, PLY or URDF files under ``--objects DIR``. The class is the first
  folder below DIR, or the file's stem for files directly in DIR; mesh files in a folder that
  holds a URDF belong to that URDF and are not assets of their own, and a PLY beside an OBJ of
  the same name is the same model. Dataset layouts recognised:

  - BOP: ``DIR/models/obj_000001.ply`` (beside ``models_info.json``), or DIR the models folder
    itself: only that folder is read (not ``models_eval`` and the like); class ``obj_000001``;
    millimetres.
  - YCB: ``DIR/002_master_chef_can/google_16k/textured.obj``: one asset per object folder, from
    its first resolution folder of ``YCB_RESOLUTIONS`` with a mesh (``textured.obj`` first);
    class ``002_master_chef_can``.
  - Google Scanned Objects: ``DIR/<name>/meshes/model.obj`` with its texture in
    ``DIR/<name>/materials/textures/``; class ``<name>``.

  Every user mesh is checked when the library is made (:mod:`datagen.mesh_files`; PLY files
  are converted to cached OBJ files then), so bad files stop a run before it writes anything.
  ``--objects-scale`` (``OBJECT_SCALES``) sets the unit, recorded as each scene object's
  ``scale``: ``auto`` millimetres for a BOP folder and metres otherwise, ``m``, ``mm``, or
  ``fit``: each object scaled uniformly so its largest extent is drawn in ``FIT_EXTENT`` metres.
"""
from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datagen import shapes
from datagen.mesh_files import MESH_SUFFIXES, MeshFile, urdf_extent, user_mesh
from datagen.meshes import write_obj
from manifests.errors import ConfigError, InputError

VARIANTS = 64
MESH_VERSION = "v3"  # the cached OBJ files (v3: with UVs); bump when the files change
SHAPES_SEED = "v2"  # seeds each variant's dimensions: changing it changes every parametric mesh
PYBULLET_CLASSES = {"duck": ["duck_vhacd.urdf"], "teddy": ["teddy_vhacd.urdf"],
                    "pybullet_mug": ["objects/mug.urdf"],
                    "blob": [f"random_urdfs/{i:03d}/{i:03d}.urdf" for i in range(1000)]}
UNSEEN_SHARE = 0.25  # share of each class's meshes held out as unseen instances
ALL, SEEN, UNSEEN, MIXED = "all", "seen", "unseen", "mixed"
POOLS = (ALL, SEEN, UNSEEN, MIXED)  # MIXED: each object drawn from seen or unseen at random
GROUPS = {"paper": list(shapes.CLASSES), "pybullet": list(PYBULLET_CLASSES)}
YCB_RESOLUTIONS = ("google_16k", "google_64k", "google_512k", "poisson", "tsdf")  # YCB mesh folders, preferred first
BOP_MODEL = re.compile(r"obj_\d+\.ply")
OBJECT_SCALES = ("auto", "m", "mm", "fit")  # --objects-scale
FIT_EXTENT = (0.06, 0.25)  # metres: the largest extent of a user object under --objects-scale fit


@dataclass(frozen=True)
class Asset:
    """One mesh: its stable id, class name, file (``.obj`` or ``.urdf``) and whether to recolour it."""

    mesh_id: str
    category: str
    path: Path
    recolor: bool

    @property
    def source(self) -> str:
        """``parametric``, ``pybullet_data`` or ``user``."""
        return self.mesh_id.partition("/")[0]

    @property
    def is_urdf(self) -> bool:
        """URDF files are loaded with ``loadURDF``; OBJ files become one mesh body."""
        return self.path.suffix.lower() == ".urdf"


def default_cache_dir() -> Path:
    """``$AMODAL_CACHE`` or ``~/.cache/amodal``: where generated meshes and textures live."""
    return Path(os.environ.get("AMODAL_CACHE", Path.home() / ".cache" / "amodal"))


def pybullet_data_dir() -> Path:
    """The folder of the ``pybullet_data`` package."""
    import pybullet_data
    return Path(pybullet_data.getDataPath())


def variant_rng(category: str, variant: int) -> np.random.Generator:
    """The generator of one parametric variant, fixed by its name (same on every machine)."""
    digest = hashlib.sha256(f"{SHAPES_SEED}/{category}/{variant}".encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def _bop_models(root: Path) -> Path | None:
    """The BOP models folder ``root/models`` or ``root`` itself, when it holds ``obj_NNNNNN.ply`` files."""
    for folder in (root / "models", root):
        if folder.is_dir() and any(BOP_MODEL.fullmatch(p.name) for p in folder.glob("obj_*.ply")):
            return folder
    return None


def _ycb_mesh(folder: Path) -> Path | None:
    """The one mesh of a YCB object folder: from its first resolution folder with a mesh file,
    ``textured.obj`` before other OBJ files before PLY files; None when it is no YCB folder."""
    for resolution in YCB_RESOLUTIONS:
        found = [p for p in (folder / resolution).glob("*") if p.suffix in MESH_SUFFIXES and p.is_file()]
        if found:
            return min(found, key=lambda p: (p.name != "textured.obj", p.suffix != ".obj", p.name))
    return None


def _user_assets(root: Path) -> tuple[dict[str, list[str]], bool]:
    """The user's assets by class (paths relative to ``root``) and whether ``root`` is a BOP
    models folder (see the module docstring)."""
    if not root.is_dir():
        raise InputError(f"objects folder {root}: not a folder")
    bop = _bop_models(root)
    if bop is not None:
        models = sorted(p for p in bop.glob("obj_*.ply") if BOP_MODEL.fullmatch(p.name))
        return {p.stem: [p.relative_to(root).as_posix()] for p in models}, True
    ycb = {d.name: mesh for d in sorted(root.iterdir()) if d.is_dir() and (mesh := _ycb_mesh(d)) is not None}
    urdfs = sorted(root.rglob("*.urdf"))
    urdf_dirs = {p.parent for p in urdfs}
    objs = sorted(root.rglob("*.obj"))
    named = set(objs)
    plys = [p for p in sorted(root.rglob("*.ply")) if p.with_suffix(".obj") not in named]
    meshes = [p for p in objs + plys if not any(d in urdf_dirs for d in [p.parent, *p.parents])]
    found: dict[str, list[str]] = {}
    for path in urdfs + meshes:
        rel = path.relative_to(root)
        category = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        if category not in ycb:
            found.setdefault(category, []).append(rel.as_posix())
    for category, mesh in ycb.items():
        found[category] = [mesh.relative_to(root).as_posix()]
    if not found:
        raise InputError(f"objects folder {root}: no .obj, .ply or .urdf files found")
    return found, False


class Library:
    """The classes a scene may draw from and the assets of each (see the module docstring)."""

    def __init__(self, cache_dir: str | os.PathLike | None = None, objects_dir: str | os.PathLike | None = None):
        self.cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        self.objects_dir = Path(objects_dir) if objects_dir is not None else None
        self.user, self.bop = _user_assets(self.objects_dir) if self.objects_dir is not None else ({}, False)
        self.meshes: dict[str, MeshFile] = {rel: user_mesh(self.objects_dir / rel, self.cache_dir)
                                            for files in self.user.values() for rel in files
                                            if not rel.endswith(".urdf")}

    @property
    def classes(self) -> list[str]:
        """Every class name this library can draw."""
        return list(shapes.CLASSES) + list(PYBULLET_CLASSES) + sorted(self.user)

    def default_classes(self) -> list[str]:
        """The user's classes when ``--objects`` is given, else the 14 paper classes."""
        return sorted(self.user) if self.user else list(shapes.CLASSES)

    def expand(self, names: list[str] | None) -> list[str]:
        """Class names with the groups ``paper``, ``pybullet`` and ``user`` expanded; checked."""
        if not names:
            return self.default_classes()
        groups = dict(GROUPS, user=sorted(self.user))
        out: list[str] = []
        for name in names:
            for item in groups.get(name, [name]):
                if item not in self.classes:
                    raise ConfigError("classes", names, f"unknown class {item!r} (known: {', '.join(self.classes)}, "
                                                        f"or the groups paper, pybullet, user)")
                if item not in out:
                    out.append(item)
        return out

    def options(self, category: str) -> list[str]:
        """The mesh ids of ``category``, in the fixed order random draws index."""
        if category in shapes.BUILDERS:
            return [f"parametric/{category}/{v:03d}" for v in range(VARIANTS)]
        if category in PYBULLET_CLASSES:
            return [f"pybullet_data/{rest}" for rest in PYBULLET_CLASSES[category]]
        return [f"user/{rest}" for rest in self.user[category]]

    def pool_of(self, category: str, mesh_id: str) -> str:
        """``unseen`` for the last quarter of a class's meshes (at least one, when it has two or
        more), ``seen`` for the rest: a split of object instances that training and held-out
        scenes can keep apart."""
        options = self.options(category)
        held = max(1, int(len(options) * UNSEEN_SHARE)) if len(options) > 1 else 0
        return UNSEEN if options.index(mesh_id) >= len(options) - held else SEEN

    def sample(self, category: str, rng: np.random.Generator, pool: str = ALL) -> Asset:
        """A random asset of ``category`` from instance ``pool`` (``all``, ``seen``, ``unseen``;
        a class with a single mesh has no unseen instance and gives its one mesh)."""
        options = self.options(category)
        if pool != ALL:
            options = [m for m in options if self.pool_of(category, m) == pool] or options
        return self.resolve(options[int(rng.integers(len(options)))])

    def resolve(self, mesh_id: str) -> Asset:
        """The asset named ``mesh_id``, generating a parametric mesh's file if it is missing."""
        source, _, rest = mesh_id.partition("/")
        if source == "parametric":
            category, _, variant = rest.partition("/")
            if category not in shapes.BUILDERS or not variant.isdigit():
                raise InputError(f"mesh id {mesh_id!r}: unknown parametric mesh")
            path = self.cache_dir / "meshes" / MESH_VERSION / f"{category}_{variant}.obj"
            if not path.exists():
                write_obj(path, shapes.build(category, variant_rng(category, int(variant))))
            return Asset(mesh_id, category, path, recolor=True)
        if source == "pybullet_data":
            category = next((c for c, files in PYBULLET_CLASSES.items() if rest in files), None)
            if category is None:
                raise InputError(f"mesh id {mesh_id!r}: not a pybullet_data asset of this library")
            return Asset(mesh_id, category, pybullet_data_dir() / rest, recolor=category == "blob")
        if source == "user" and self.objects_dir is not None:
            category = next((c for c, files in self.user.items() if rest in files), None)
            if category is not None:
                path = self.meshes[rest].path if rest in self.meshes else self.objects_dir / rest
                return Asset(mesh_id, category, path, recolor=False)
        raise InputError(f"mesh id {mesh_id!r}: not found (user meshes need the same --objects folder)")

    def unit_scale(self, asset: Asset, objects_scale: str) -> float:
        """The scale that draws user ``asset`` in metres under ``objects_scale`` ``auto``, ``m`` or
        ``mm`` (``auto``: millimetres in a BOP models folder, else metres)."""
        return 0.001 if objects_scale == "mm" or (objects_scale == "auto" and self.bop) else 1.0

    def largest_extent(self, asset: Asset) -> float:
        """The longest side of user ``asset``'s bounding box in its file's units (for ``fit``)."""
        rest = asset.mesh_id.partition("/")[2]
        extent = self.meshes[rest].extent if rest in self.meshes else urdf_extent(str(asset.path))
        if max(extent) <= 0:
            raise InputError(f"{asset.path}: a mesh of no size (all vertices at one point)")
        return float(max(extent))
