"""``amodal generate`` in-process: a tiny dataset, --shard slices that merge into the whole, and
one-line errors (exit 2) for bad input."""
from __future__ import annotations

import json

import numpy as np
import pytest
from datagen_fixtures import cache_dir  # noqa: F401

import manifests
from amodal.cli import main
from datagen.config import GenerateConfig
from datagen.pipeline import run as generate
from manifests.errors import InputError

TINY = ["--views", "1", "--width", "64", "--height", "48", "--objects-per-scene", "2:3", "--shard-scenes", "1"]


def test_generate_smoke(tmp_path, cache_dir, capsys):
    out = tmp_path / "ds"
    # views from above: at 64 px wide the older model's edge test takes an oblique table for depth edges
    assert main(["generate", "--out", str(out), "--scenes", "2", "--depth-noise", "realsense", "--setup", "bin",
                 "--classes", "mug", "duck", "--elevation", "55:90", "--cache", str(cache_dir), *TINY]) == 0
    assert "wrote" in capsys.readouterr().out
    ds = manifests.load(out)
    assert len(ds) == 2 and set(ds.manifest["producer"]["config"]["classes"]) == {"mug", "duck"}
    s = ds[0]
    assert s.rgb.shape == (48, 64, 3) and set(s.categories) <= {"mug", "duck"}
    assert 0.15 < (s.depth == 0).mean() < 0.4
    assert s.meta["depth_noise"] == "realsense" and s.meta["scene"]["setup"]["kind"] == "bin"
    assert s.meta["scene"]["foam"] is None or s.meta["scene"]["foam"]["cover"] is None


def test_generate_foam_cover(tmp_path, cache_dir):
    out = tmp_path / "buried"
    assert main(["generate", "--out", str(out), "--scenes", "1", "--foam-cover", "0.4:0.6", "--foam-depth", "1:2",
                 "--cache", str(cache_dir), *TINY]) == 0
    foam = manifests.load(out)[0].meta["scene"]["foam"]
    assert 0.4 <= foam["cover"] <= 0.6 and 0.01 <= foam["depth"] <= 0.02 and foam["sphere_count"] > 0


def test_shard_slices_merge_into_the_whole(tmp_path, cache_dir):
    common = ["--scenes", "3", "--cache", str(cache_dir), *TINY]
    assert main(["generate", "--out", str(tmp_path / "whole"), *common]) == 0
    for i in range(2):
        assert main(["generate", "--out", str(tmp_path / f"part{i}"), "--shard", f"{i}/2", *common]) == 0
    assert main(["manifest", "merge", str(tmp_path / "part0"), str(tmp_path / "part1"),
                 "--out", str(tmp_path / "merged")]) == 0
    whole, merged = manifests.load(tmp_path / "whole"), manifests.load(tmp_path / "merged")
    assert whole.keys == merged.keys
    assert all(np.array_equal(whole[i].rgb, merged[i].rgb) for i in range(len(whole)))


@pytest.mark.parametrize("args, message", [
    (["--objects-per-scene", "0:2"], "--objects-per-scene: objects_per_scene=(0, 2): need 1 <= MIN <= MAX"),
    (["--classes", "unicorn"], "unknown class 'unicorn'"),
    (["--objects", "/no/such/folder"], "objects folder /no/such/folder: not a folder"),
    (["--foam-depth", "1:30"], "--foam-depth: foam_depth=(0.01, 0.3): need 0 <= MIN <= MAX <= 0.2 m"),
    (["--shard", "3/2"], "--shard: shard='3/2': need slice I/N with 0 <= I < N"),
    (["--foam-cover", "0:0.5"], "--foam-cover: foam_cover=(0.0, 0.5): need 0 < MIN <= MAX <= 1"),
    (["--foam-cover", "0.3:0.7", "--foam-depth", "0:2"],
     "--foam-depth: foam_depth=(0.0, 0.02): foam_cover needs a foam depth MIN >= 0.001 m"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, cache_dir, capsys, args, message):
    assert main(["generate", "--out", str(tmp_path / "bad"), "--scenes", "1", "--cache", str(cache_dir),
                 *TINY, *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("amodal: error: ") and message in err and "\n" not in err


@pytest.mark.parametrize("changes, message", [
    ({"scenes": 0}, "scenes=0: need >= 1"),
    ({"width": 8}, "width=8: need 16..4096"),
    ({"foam_depth": (0.05, 0.01)}, "foam_depth=(0.05, 0.01): need 0 <= MIN <= MAX <= 0.2 m"),
    ({"renderer": "povray"}, "renderer='povray': use one of pybullet, blender"),
    ({"renderer": "blender", "samples": 0}, "samples=0: need >= 1"),
])
def test_library_errors_name_the_config_field(tmp_path, changes, message):
    with pytest.raises(InputError) as raised:
        generate(GenerateConfig(**changes), tmp_path / "bad")
    assert str(raised.value) == message


@pytest.mark.parametrize("args, message", [
    (["--foam-depth", "deep"], "MIN:MAX"),
    (["--workers", "0"], "argument --workers: must be >= 1, got 0"),
])
def test_unparsable_value_is_a_usage_error(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--out", str(tmp_path / "bad"), *args])
    assert exc.value.code == 2 and message in capsys.readouterr().err


def test_resuming_into_another_job_is_refused(tmp_path, cache_dir, capsys):
    out = tmp_path / "ds"
    assert main(["generate", "--out", str(out), "--scenes", "1", "--cache", str(cache_dir), *TINY]) == 0
    assert main(["generate", "--out", str(out), "--scenes", "1", "--seed", "9", "--cache", str(cache_dir), *TINY]) == 2
    assert "different job" in capsys.readouterr().err
    assert json.loads((out / "job.json").read_text())["producer"]["seed"] == 0


def test_the_command_s_defaults_are_the_config_s():
    from amodal.cli import build_parser
    from amodal.commands.generate import config_of
    args = build_parser().parse_args(["generate", "--out", "x"])
    assert config_of(args) == GenerateConfig()
    given = build_parser().parse_args(["generate", "--out", "x", "--foam-depth", "1:2.5", "--neutral-objects", "0.2"])
    assert config_of(given).foam_depth == (0.01, 0.025) and config_of(given).neutral_objects == 0.2
