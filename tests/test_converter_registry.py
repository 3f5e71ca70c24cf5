"""A converter registered from outside the package (``converters.CONVERTERS``) is an ``amodal convert``
format with its own options, help and shard size, and ``converters.convert`` runs any format by name."""
import json
from pathlib import Path

import numpy as np
import pytest

import converters
import manifests
from amodal.cli import main
from converters import CONVERTERS, Converter, Plan
from manifests.errors import ConfigError, InputError

SIZE = (48, 64)  # (H, W) of the toy's images


def toy_image(colour: int, task: dict) -> manifests.Sample:
    """One ``<key>.json`` of the toy source (``{"box": [x0, y0, x1, y1]}``) -> a sample with one box."""
    x0, y0, x1, y1 = task["box"]
    mask = np.zeros((1, *SIZE), bool)
    mask[0, y0:y1, x0:x1] = True
    rgb = np.where(mask[0, :, :, None], colour, 30).astype(np.uint8).repeat(3, axis=2)
    return manifests.Sample(rgb=rgb, depth=np.full(SIZE, 0.8, np.float32), visible_masks=mask, amodal_masks=mask,
                            key=task["key"])


def toy_options(parser) -> None:
    parser.add_argument("src", help="a folder of <key>.json boxes")
    parser.add_argument("--colour", type=int, default=200, help="grey level of the boxes (toy option)")


def toy_plan(root: str, options) -> Plan:
    tasks = [{"split": "test", "source": p.name, "key": p.stem, "box": json.loads(p.read_text())["box"]}
             for p in sorted(Path(root).glob("*.json"))]
    return Plan("toy", toy_image, options.colour, tasks, {"config": {"colour": options.colour}})


@pytest.fixture()
def toy(tmp_path):
    """The toy converter registered (shard size 1), and a source folder of two boxes; unregistered after."""
    src = tmp_path / "src"
    src.mkdir()
    for key, box in (("a", [2, 3, 20, 30]), ("b", [10, 5, 60, 40])):
        (src / f"{key}.json").write_text(json.dumps({"box": box}))
    CONVERTERS.register("toy", Converter("toy", help="boxes from JSON (a test's converter)",
                                         description="Convert the toy source.", add_options=toy_options,
                                         plan=toy_plan, shard_size=1))
    try:
        yield src
    finally:
        CONVERTERS.unregister("toy")


def help_text(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as done:
        main([*argv, "--help"])
    assert done.value.code == 0
    return capsys.readouterr().out


def test_a_registered_converter_is_listed_and_runs_through_the_command_line(toy, tmp_path, capsys):
    listed = help_text(capsys, "convert")
    assert all(name in listed for name in ("uoais-sim", "osd-amodal", "bop", "rgbd-folder", "toy"))
    assert "boxes from JSON (a test's converter)" in listed
    own = help_text(capsys, "convert", "toy")
    assert "--colour COLOUR" in own and "a folder of <key>.json boxes" in own and "(default 1)" in own

    out = tmp_path / "out"
    assert main(["convert", "toy", str(toy), "--out", str(out), "--colour", "120"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        f"wrote {out / 'manifest.json'}: 2 images (test 2), 2 instances, 0 occluded"]
    manifest = manifests.read_manifest(out)
    assert len(manifest["shards"]) == 2   # the toy's own shard size
    assert manifest["producer"]["tool"] == "amodal convert toy"
    assert manifest["producer"]["config"] == {"colour": 120, "limit": None}
    with manifests.opened(out) as ds:
        b = ds.get("b")
        assert b.visible_masks.sum() == 50 * 35 and np.array_equal(b.amodal_masks, b.visible_masks)
        assert b.rgb[20, 30].tolist() == [120] * 3 and b.rgb[0, 0].tolist() == [30] * 3


def test_an_unregistered_converter_is_no_format(toy, capsys):
    CONVERTERS.unregister("toy")
    assert "toy" not in help_text(capsys, "convert")
    with pytest.raises(SystemExit) as done:
        main(["convert", "toy", str(toy), "--out", str(toy.parent / "out")])
    assert done.value.code == 2 and "invalid choice: 'toy'" in capsys.readouterr().err


def test_the_library_runs_a_converter_by_name_with_its_defaults(toy, tmp_path):
    path = converters.convert("toy", toy, tmp_path / "one", limit=1, shard_size=4)
    manifest = manifests.read_manifest(path)
    assert manifest["stats"]["num_images"] == 1 and len(manifest["shards"]) == 1
    assert manifest["producer"]["config"] == {"colour": 200, "limit": 1}
    with pytest.raises(ConfigError, match="no option of converter toy"):
        converters.convert("toy", toy, tmp_path / "two", {"color": 1})
    with pytest.raises(ConfigError, match=r"split=None: converter bop needs it \(--split\)"):
        converters.convert("bop", toy, tmp_path / "three")
    with pytest.raises(InputError, match="unknown converter 'nope': expected one of uoais-sim, osd-amodal"):
        converters.convert("nope", toy, tmp_path / "four")
    with pytest.raises(InputError, match="no such source folder"):
        converters.convert("toy", tmp_path / "missing", tmp_path / "five")
    assert not any((tmp_path / name).exists() for name in ("two", "three", "four", "five"))
