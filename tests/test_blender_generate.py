"""``amodal generate --renderer blender`` in-process on a tiny dataset: Blender's images of the
same scenes, the same for any --workers, amodal masks that contain the visible ones; and exit 2
with the install command when bpy is missing (a subprocess whose import system refuses bpy)."""
from __future__ import annotations

import numpy as np
import pytest
from blender_fixtures import run_without_bpy

import manifests
from amodal.cli import main

TINY = ["--scenes", "2", "--views", "1", "--width", "64", "--height", "48", "--objects-per-scene", "3:3",
        "--setup", "bin", "--foam-depth", "3:5", "--classes", "mug", "bowl", "bottle", "--shard-scenes", "1"]


def test_generate_with_blender(tmp_path, capsys):
    """Blender images of the same scenes as the default renderer's, identical for 1 or 2 workers."""
    pytest.importorskip("bpy")
    common = [*TINY, "--cache", str(tmp_path / "cache")]
    blender = ["--renderer", "blender", "--samples", "2"]
    assert main(["generate", "--out", str(tmp_path / "b1"), *blender, *common]) == 0
    assert main(["generate", "--out", str(tmp_path / "b2"), "--workers", "2", *blender, *common]) == 0
    assert main(["generate", "--out", str(tmp_path / "pybullet"), *common]) == 0
    capsys.readouterr()
    one, two, pybullet = (manifests.load(tmp_path / name) for name in ("b1", "b2", "pybullet"))
    assert one.manifest["producer"]["config"]["renderer"] == "blender"
    assert len(one) == len(two) == len(pybullet) == 2
    for a, b, c in zip(one, two, pybullet):
        assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
        assert a.meta["scene"] == c.meta["scene"]
        assert a.rgb.shape == (48, 64, 3) and not np.array_equal(a.rgb, c.rgb)
        assert (a.visible_masks <= a.amodal_masks).all()


def test_generate_without_bpy_says_how_to_install(tmp_path):
    result = run_without_bpy(f"""
        from amodal.cli import main
        raise SystemExit(main(["generate", "--out", {str(tmp_path / "out")!r}, "--renderer", "blender"]))
    """)
    assert result.returncode == 2, result.stderr
    err = result.stderr.strip().splitlines()[-1]  # lines before it: pybullet's import banner
    assert err.startswith("amodal: error: ") and 'pip install ".[blender]"' in err
