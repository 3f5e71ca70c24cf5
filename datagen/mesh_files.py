"""User mesh files (``--objects``): PLY and OBJ meshes checked and made into OBJ files that both
renderers load (PyBullet ``createVisualShape(fileName=...)``, Blender's OBJ import).

Read formats:

- PLY 1.0, ``ascii``, ``binary_little_endian`` or ``binary_big_endian``. Element ``vertex``:
  ``x y z`` (any numeric type), optional normals ``nx ny nz``, optional texture coordinates
  (``s t``, ``u v`` or ``texture_u texture_v``; OBJ's convention, v = 0 at the image's bottom),
  optional colours ``red green blue`` (``uchar`` 0..255 or floating 0..1). Element ``face``: a
  list ``vertex_indices`` (or ``vertex_index``) of 0-based vertex indices; polygons are fanned
  from their first vertex into triangles; an optional list ``texcoord`` of ``u v`` pairs per
  corner (MeshLab) is used instead of per-vertex coordinates. Other elements and properties are
  skipped. A header line ``comment TextureFile NAME`` (as BOP models have) names the texture
  image, relative to the PLY's folder.
- OBJ: read only to check it (``v`` and ``f`` lines) and to find its extent; the textures its
  ``mtllib`` files name with ``map_Kd`` must exist beside the MTL, or, for Google Scanned Objects
  (``<name>/meshes/model.obj``), in ``<name>/materials/textures/``.

Output: a PLY becomes ``<cache>/user_meshes/<CONVERT_VERSION>/<digest>/mesh.obj`` (``v``,
``vt``, ``vn``, ``f``; the file's own units: the scale that draws it in metres is the scene
object's ``scale``, so one converted file serves every ``--objects-scale``), with ``mesh.mtl``
(``map_Kd``) and the texture copied beside it when it has one; ``<digest>`` is the sha256 of the
source file and its texture, so an edited file converts anew. A PLY with vertex colours and no
texture gets its colours baked into ``colours.png``: one texel per triangle, holding the mean of
its corners' colours, the triangle's three texture coordinates at that texel's centre (PyBullet
ignores an MTL's ``Kd``, so a texture is the one colour both renderers show). An OBJ whose
textures lie in the Google Scanned Objects place is copied there too, its MTL pointing at the
copied textures; other OBJ files are used where they are. ``info.json``, written last, holds the
extent and marks a finished conversion; every file is written atomically.
"""
from __future__ import annotations

import functools
import hashlib
import json
import logging
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from manifests import atomic
from manifests.errors import InputError

CONVERT_VERSION = "v1"
MESH_SUFFIXES = (".obj", ".ply")
PLY_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
             "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
UV_NAMES = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"))
FACE_LISTS = ("vertex_indices", "vertex_index")

log = logging.getLogger(__name__)


@dataclass
class PlyMesh:
    """A PLY file's mesh in its own units: ``vertices`` (V, 3) float64, ``faces`` (F, 3) int64
    triangles, and when the file has them ``normals`` (V, 3) float64, ``uvs`` (V, 2) float64 per
    vertex or ``corner_uvs`` (F, 3, 2) float64 per triangle corner, ``colors`` (V, 3) float64 in
    0..1, and ``texture``, the image file its ``comment TextureFile`` line names."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    corner_uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    texture: Path | None = None


@dataclass(frozen=True)
class MeshFile:
    """A checked user mesh: the OBJ ``path`` the renderers load and its bounding box's side
    lengths ``extent`` (x, y, z) in the file's units."""

    path: Path
    extent: tuple[float, float, float]


@dataclass
class _Property:
    name: str
    dtype: str  # numpy type code without byte order
    count: str | None = None  # type of a list's length; None for a single value


@dataclass
class _Element:
    name: str
    count: int
    properties: list[_Property]


def _header(data: bytes, path: Path) -> tuple[str, list[_Element], list[str], int]:
    """(format, elements, comments, offset of the body) of a PLY file's bytes."""
    end = re.search(rb"end_header[ \t]*\r?\n", data)
    if not data.startswith(b"ply") or end is None:
        raise InputError(f"{path}: not a PLY mesh (no 'ply ... end_header' header)")
    fmt, elements, comments = None, [], []
    for line in data[:end.start()].decode("latin-1").splitlines()[1:]:
        words = line.split()
        try:
            if not words or words[0] == "obj_info":
                continue
            if words[0] == "comment":
                comments.append(line.strip()[len("comment"):].strip())
            elif words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                elements.append(_Element(words[1], int(words[2]), []))
            elif words[0] == "property" and words[1] == "list":
                elements[-1].properties.append(_Property(words[4], PLY_TYPES[words[3]], PLY_TYPES[words[2]]))
            elif words[0] == "property":
                elements[-1].properties.append(_Property(words[2], PLY_TYPES[words[1]]))
            else:
                raise ValueError
        except (IndexError, KeyError, ValueError):
            raise InputError(f"{path}: PLY header line {line.strip()!r} not understood") from None
    if fmt not in PLY_FORMATS:
        raise InputError(f"{path}: PLY format {fmt!r} not supported (use ascii, binary_little_endian or "
                         f"binary_big_endian)")
    return fmt, elements, comments, end.end()


def _columns(table: np.ndarray, element: _Element, lengths: list[int], counted: bool) -> dict:
    """Columns of a table of same-layout records by property (lists as (N, length) arrays);
    ``counted``: each list's length is a column of its own before it."""
    out, col = {}, 0
    for prop, n in zip(element.properties, lengths):
        if prop.count is None:
            out[prop.name] = table[:, col]
            col += 1
        else:
            col += counted
            out[prop.name] = table[:, col:col + n]
            col += n
    return out


def _empty(element: _Element) -> dict:
    return {p.name: np.zeros((0,) if p.count is None else (0, 0)) for p in element.properties}


def _ascii_element(tokens: list[bytes], pos: int, element: _Element) -> tuple[dict, int]:
    """The values of one element of an ascii PLY body, and the position after it: read as one
    table when every record's lists are as long as the first record's, else record by record."""
    if element.count == 0:
        return _empty(element), pos
    lengths, at = [], pos
    for prop in element.properties:
        lengths.append(1 if prop.count is None else int(float(tokens[at])))
        at += 1 if prop.count is None else 1 + lengths[-1]
    width, n = at - pos, element.count
    block = tokens[pos:pos + width * n]
    if len(block) == width * n:
        table = np.array(block, dtype=np.float64).reshape(n, width)
        starts = np.cumsum([0] + [1 if p.count is None else 1 + k for p, k in zip(element.properties, lengths)])
        if all(p.count is None or np.all(table[:, s] == k) for p, s, k in zip(element.properties, starts, lengths)):
            return _columns(table, element, lengths, counted=True), pos + width * n
    values: dict[str, list] = {p.name: [] for p in element.properties}
    for _ in range(n):
        for prop in element.properties:
            k = 1 if prop.count is None else int(float(tokens[pos]))
            start = pos + (prop.count is not None)
            if start + k > len(tokens):
                raise ValueError("truncated")
            row = np.array(tokens[start:start + k], dtype=np.float64)
            values[prop.name].append(row[0] if prop.count is None else row)
            pos = start + k
    return {p.name: np.array(values[p.name]) if p.count is None else values[p.name] for p in element.properties}, pos


def _binary_element(data: bytes, offset: int, element: _Element, order: str) -> tuple[dict, int]:
    """The values of one element of a binary PLY body (byte ``order`` ``<`` or ``>``), and the
    offset after it: read as one record array when every record's lists are as long as the
    first record's, else record by record."""
    if element.count == 0:
        return _empty(element), offset
    lengths, at = [], offset
    for prop in element.properties:
        if prop.count is None:
            lengths.append(1)
            at += np.dtype(prop.dtype).itemsize
        else:
            lengths.append(int(np.frombuffer(data, order + prop.count, 1, at)[0]))
            at += np.dtype(prop.count).itemsize + lengths[-1] * np.dtype(prop.dtype).itemsize
    fields = []
    for k, (prop, n) in enumerate(zip(element.properties, lengths)):
        if prop.count is None:
            fields.append((f"p{k}", order + prop.dtype))
        else:
            fields += [(f"n{k}", order + prop.count), (f"p{k}", order + prop.dtype, (n,))]
    layout = np.dtype(fields)
    if len(data) - offset >= layout.itemsize * element.count:
        records = np.frombuffer(data, layout, element.count, offset)
        if all(p.count is None or np.all(records[f"n{k}"] == n)
               for k, (p, n) in enumerate(zip(element.properties, lengths))):
            table = {p.name: records[f"p{k}"].astype(np.float64) for k, p in enumerate(element.properties)}
            return table, offset + layout.itemsize * element.count
    values: dict[str, list] = {p.name: [] for p in element.properties}
    for _ in range(element.count):
        for prop in element.properties:
            n = 1
            if prop.count is not None:
                n = int(np.frombuffer(data, order + prop.count, 1, offset)[0])
                offset += np.dtype(prop.count).itemsize
            row = np.frombuffer(data, order + prop.dtype, n, offset).astype(np.float64)
            values[prop.name].append(row[0] if prop.count is None else row)
            offset += n * np.dtype(prop.dtype).itemsize
    return ({p.name: np.array(values[p.name]) if p.count is None else values[p.name] for p in element.properties},
            offset)


def _fan(lists, corners=None) -> tuple[np.ndarray, np.ndarray | None]:
    """Triangles (T, 3) of polygons given as an (F, n) array or a list of index arrays, fanned
    from their first vertex, and their corners' ``u v`` values ((F, 2n) or a list) fanned alike."""
    if isinstance(lists, np.ndarray) and lists.ndim == 2 and lists.shape[1] >= 3:
        fans = [[0, i, i + 1] for i in range(1, lists.shape[1] - 1)]
        uv = None if corners is None else corners.reshape(len(lists), -1, 2)
        return (np.concatenate([lists[:, f] for f in fans]),
                None if uv is None else np.concatenate([uv[:, f] for f in fans]))
    tris, uvs = [], []
    for k, poly in enumerate(lists):
        if len(poly) < 3:
            raise ValueError(f"face {k} has {len(poly)} vertices")
        fans = [[0, i, i + 1] for i in range(1, len(poly) - 1)]
        tris += [poly[f] for f in fans]
        if corners is not None:
            uvs += [np.asarray(corners[k]).reshape(-1, 2)[f] for f in fans]
    return np.array(tris), None if corners is None else np.array(uvs)


def read_ply(path: str | Path) -> PlyMesh:
    """The mesh of a PLY file (see the module docstring); InputError naming the file when it is
    not one."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    fmt, elements, comments, start = _header(data, path)
    values: dict[str, dict] = {}
    try:
        if fmt == "ascii":
            tokens, pos = data[start:].split(), 0
            for element in elements:
                values[element.name], pos = _ascii_element(tokens, pos, element)
        else:
            offset = start
            for element in elements:
                values[element.name], offset = _binary_element(data, offset, element, PLY_FORMATS[fmt])
    except (ValueError, IndexError, TypeError):
        raise InputError(f"{path}: PLY body truncated or not matching its header") from None
    vertex, face = values.get("vertex", {}), values.get("face", {})
    if not all(k in vertex for k in "xyz") or not len(vertex["x"]):
        raise InputError(f"{path}: PLY without vertices (element vertex with x y z)")
    indices = next((face[name] for name in FACE_LISTS if name in face), None)
    if indices is None or not len(indices):
        raise InputError(f"{path}: PLY without faces (element face with vertex_indices)")
    try:
        faces, corner_uvs = _fan(indices, face.get("texcoord"))
    except ValueError as exc:
        raise InputError(f"{path}: {exc}") from None
    vertices = np.stack([vertex[k] for k in "xyz"], axis=1)
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"{path}: face vertex indices outside 0..{len(vertices) - 1}")
    if not np.isfinite(vertices).all():
        raise InputError(f"{path}: vertex coordinates not finite")
    mesh = PlyMesh(vertices, faces, corner_uvs=corner_uvs)
    if all(k in vertex for k in ("nx", "ny", "nz")):
        mesh.normals = np.stack([vertex[k] for k in ("nx", "ny", "nz")], axis=1)
    uv = next((names for names in UV_NAMES if all(k in vertex for k in names)), None)
    if uv is not None:
        mesh.uvs = np.stack([vertex[k] for k in uv], axis=1)
    if all(k in vertex for k in ("red", "green", "blue")):
        colour_type = next(p.dtype for e in elements if e.name == "vertex" for p in e.properties if p.name == "red")
        scale = 255.0 if colour_type == "u1" else 1.0
        mesh.colors = np.clip(np.stack([vertex[k] for k in ("red", "green", "blue")], axis=1) / scale, 0, 1)
    named = _texture_name(comments)
    if named is not None:
        mesh.texture = path.parent / named
        if not mesh.texture.is_file():
            raise InputError(f"{path}: texture {named} (comment TextureFile) not found")
        if mesh.uvs is None and mesh.corner_uvs is None:
            raise InputError(f"{path}: names texture {named} but has no texture coordinates")
    return mesh


def _texture_name(comments: list[str]) -> str | None:
    """The image a PLY's ``comment TextureFile NAME`` line names, if any."""
    return next((c.split(None, 1)[1].strip() for c in comments if c.startswith("TextureFile") and " " in c), None)


def _extent(vertices: np.ndarray) -> tuple[float, float, float]:
    return tuple(float(v) for v in vertices.max(axis=0) - vertices.min(axis=0))


def _colour_texture(mesh: PlyMesh) -> tuple[np.ndarray, np.ndarray]:
    """(RGB image (S, S, 3) uint8, per-triangle texture coordinates (F, 2)): one texel per
    triangle holding its corners' mean colour (see the module docstring)."""
    n = len(mesh.faces)
    side = int(np.ceil(np.sqrt(n)))
    image = np.zeros((side * side, 3), dtype=np.uint8)
    image[:n] = np.round(mesh.colors[mesh.faces].mean(axis=1) * 255).astype(np.uint8)
    k = np.arange(n)
    uv = np.stack([(k % side + 0.5) / side, 1 - (k // side + 0.5) / side], axis=1)
    return image.reshape(side, side, 3), uv


def _rows(line: str, values: np.ndarray) -> str:
    """``line``, a ``%`` template of one row ending in a newline, filled with each row of the
    (N, k) ``values`` (one ``%`` over all rows: fast for big meshes)."""
    return (line * len(values)) % tuple(np.asarray(values).ravel().tolist())


def _obj_text(mesh: PlyMesh, uvs: np.ndarray | None, uv_index: np.ndarray | None, material: bool) -> str:
    """OBJ text of ``mesh`` with texture coordinates ``uvs`` indexed per triangle corner by
    ``uv_index`` (F, 3) (0-based), using material ``material0`` of ``mesh.mtl`` when ``material``."""
    parts = ["mtllib mesh.mtl\nusemtl material0\n" if material else "", "o mesh\n",
             _rows("v %.9g %.9g %.9g\n", mesh.vertices)]
    corner = [mesh.faces + 1]  # per corner: vertex, [texture coordinate], [normal] (the vertex's)
    if uvs is not None:
        parts.append(_rows("vt %.9g %.9g\n", uvs))
        corner.append(uv_index + 1)
    if mesh.normals is not None:
        parts.append(_rows("vn %.9g %.9g %.9g\n", mesh.normals))
        corner.append(mesh.faces + 1)
    form = {1: "%d", 2: "%d//%d" if uvs is None else "%d/%d", 3: "%d/%d/%d"}[len(corner)]
    parts.append(_rows(f"f {form} {form} {form}\n", np.stack(corner, axis=2).reshape(len(mesh.faces), -1)))
    return "".join(parts)


def _digest(*files: Path) -> str:
    h = hashlib.sha256()
    for file in files:
        h.update(file.read_bytes())
    return h.hexdigest()[:24]


def _write_ply_obj(mesh: PlyMesh, folder: Path) -> None:
    """``mesh.obj`` (+ ``mesh.mtl`` and its texture) of a PLY mesh in ``folder``."""
    uvs, uv_index, image_name = None, None, None
    if mesh.corner_uvs is not None:
        uvs, uv_index = mesh.corner_uvs.reshape(-1, 2), np.arange(3 * len(mesh.faces)).reshape(-1, 3)
    elif mesh.uvs is not None:
        uvs, uv_index = mesh.uvs, mesh.faces
    if mesh.texture is not None:
        image_name = "texture" + mesh.texture.suffix.lower()
        atomic.write_bytes(folder / image_name, mesh.texture.read_bytes())
    elif mesh.colors is not None:  # the file's own coordinates, if any, give way to the baked colours'
        import cv2  # here, not at import: ``amodal --help`` imports this module
        image, uvs = _colour_texture(mesh)
        uv_index = np.repeat(np.arange(len(mesh.faces))[:, None], 3, axis=1)
        image_name = "colours.png"
        atomic.write_bytes(folder / image_name, cv2.imencode(".png", image[..., ::-1])[1].tobytes())
    if image_name is not None:
        atomic.write_bytes(folder / "mesh.mtl", f"newmtl material0\nKd 1 1 1\nmap_Kd {image_name}\n".encode())
    atomic.write_bytes(folder / "mesh.obj", _obj_text(mesh, uvs, uv_index, image_name is not None).encode())


def _line_values(text: str, key: str) -> list[str]:
    """The rest of every line of ``text`` that starts with ``key`` (case-insensitive)."""
    return [m.strip() for m in re.findall(rf"^[ \t]*{key}[ \t]+([^\r\n]*)", text, re.M | re.I)]


def _map_name(value: str) -> str:
    """The file name of a ``map_Kd`` value (options such as ``-s 1 1 1`` come before it)."""
    return (value.split()[-1] if value.startswith("-") else value).replace("\\", "/")


def _obj_textures(path: Path, text: str) -> tuple[list[Path], dict[Path, list[tuple[str, Path]]]]:
    """(the OBJ's MTL files, for each MTL its ``map_Kd`` names and where each was found)."""
    mtls, found = [], {}
    for name in _line_values(text, "mtllib"):
        mtl = path.parent / name.replace("\\", "/")
        if not mtl.is_file():
            log.warning("%s: material library %s not found; the mesh is drawn without it", path, name)
            continue
        mtls.append(mtl)
        found[mtl] = []
        for value in _line_values(mtl.read_text(errors="replace"), "map_Kd"):
            name_kd = _map_name(value)
            places = [mtl.parent / name_kd, path.parent.parent / "materials" / "textures" / Path(name_kd).name]
            place = next((p for p in places if p.is_file()), None)
            if place is None:
                raise InputError(f"{mtl}: texture {name_kd} (map_Kd) not found")
            found[mtl].append((value, place))
    return mtls, found


def _check_obj(path: Path) -> tuple[str, np.ndarray]:
    """(text, vertices (V, 3)) of an OBJ file with at least one face; InputError otherwise."""
    text = path.read_bytes().decode("utf-8", errors="replace")
    rows, faces = [], False
    for line in text.splitlines():
        key = line[:2]
        if key in ("v ", "v\t"):
            rows.append(line[2:])
        elif key in ("f ", "f\t"):
            faces = True
    try:
        vertices = np.array(" ".join(rows).split(), dtype=np.float64)
        if vertices.size != 3 * len(rows):  # some rows hold more than x y z (w, or colours)
            vertices = np.array([row.split()[:3] for row in rows], dtype=np.float64)
    except ValueError:
        raise InputError(f"{path}: OBJ vertex lines ('v x y z') not understood") from None
    if not len(rows):
        raise InputError(f"{path}: not a mesh (no vertices: no 'v x y z' lines)")
    if not faces:
        raise InputError(f"{path}: OBJ without faces (no 'f' lines)")
    vertices = vertices.reshape(-1, 3)
    if not np.isfinite(vertices).all():
        raise InputError(f"{path}: vertex coordinates not finite")
    return text, vertices


def _obj_file(path: Path, cache_dir: Path) -> MeshFile:
    """A user OBJ checked; copied beside its textures when they are not where its MTL says."""
    text, vertices = _check_obj(path)
    mtls, found = _obj_textures(path, text)
    extent = _extent(vertices)
    if all(place == mtl.parent / _map_name(value) for mtl in mtls for value, place in found[mtl]):
        return MeshFile(path, extent)
    folder = _folder(cache_dir, path, *mtls, *(p for m in mtls for _, p in found[m]))
    if not (folder / "info.json").exists():
        mtl_texts = []
        for k, mtl in enumerate(mtls):
            mtl_text = mtl.read_text(errors="replace")
            for n, (value, place) in enumerate(found[mtl]):
                image = f"texture{k}_{n}{place.suffix.lower()}"
                atomic.write_bytes(folder / image, place.read_bytes())
                # re.sub calls the lambda now, in this iteration: ``image`` cannot bind late
                mtl_text = re.sub(rf"^([ \t]*map_Kd[ \t]+){re.escape(value)}[ \t]*$",
                                  lambda m: m.group(1) + image,  # noqa: B023
                                  mtl_text, count=1, flags=re.M | re.I)
            mtl_texts.append(mtl_text)
        atomic.write_bytes(folder / "mesh.mtl", "\n".join(mtl_texts).encode())
        kept = iter(["mtllib mesh.mtl"])  # the first mtllib line names the merged MTL, later ones go
        obj = re.sub(r"^[ \t]*mtllib[ \t][^\r\n]*$", lambda m: next(kept, ""), text, flags=re.M | re.I)
        atomic.write_bytes(folder / "mesh.obj", obj.encode())
        atomic.write_json(folder / "info.json", {"source": path.name, "extent": list(extent)})
    return MeshFile(folder / "mesh.obj", extent)


def _folder(cache_dir: Path, *files: Path) -> Path:
    return Path(cache_dir) / "user_meshes" / CONVERT_VERSION / _digest(*files)


def _ply_file(path: Path, cache_dir: Path) -> MeshFile:
    """A user PLY converted to a cached OBJ (once per content)."""
    named = _texture_name(_header(path.read_bytes(), path)[2])
    texture = None if named is None else path.parent / named
    folder = _folder(cache_dir, path, *([texture] if texture is not None and texture.is_file() else []))
    info = folder / "info.json"
    if not info.exists():
        mesh = read_ply(path)
        _write_ply_obj(mesh, folder)
        atomic.write_json(info, {"source": path.name, "extent": list(_extent(mesh.vertices))})
    return MeshFile(folder / "mesh.obj", tuple(json.loads(info.read_text())["extent"]))


def user_mesh(path: str | Path, cache_dir: str | Path) -> MeshFile:
    """The checked, loadable form of the user mesh file ``path`` (``.obj`` or ``.ply``), PLY
    files converted into ``cache_dir``; InputError naming the file when it is no usable mesh.
    Remembered per process while the file is unchanged."""
    path = Path(path)
    try:
        stat = path.stat()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return _user_mesh(str(path), str(cache_dir), stat.st_size, stat.st_mtime_ns)


@functools.cache
def _user_mesh(path: str, cache_dir: str, size: int, mtime_ns: int) -> MeshFile:
    suffix = Path(path).suffix.lower()
    if suffix == ".ply":
        return _ply_file(Path(path), Path(cache_dir))
    if suffix == ".obj":
        return _obj_file(Path(path), Path(cache_dir))
    raise InputError(f"{path}: not a mesh file this library reads (use {', '.join(MESH_SUFFIXES)})")


@functools.cache
def urdf_extent(path: str) -> tuple[float, float, float]:
    """The bounding box side lengths (x, y, z) of a URDF model as PyBullet loads it (its file's
    units; for ``--objects-scale fit``)."""
    import pybullet as pb
    client = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(path, physicsClientId=client)
        boxes = [pb.getAABB(body, link, physicsClientId=client)
                 for link in range(-1, pb.getNumJoints(body, physicsClientId=client))]
    except pb.error as exc:
        raise InputError(f"{path}: PyBullet cannot load this URDF ({exc})") from None
    finally:
        pb.disconnect(client)
    lo, hi = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
    return tuple(float(v) for v in hi - lo)
