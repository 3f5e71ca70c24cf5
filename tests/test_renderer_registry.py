"""A renderer registered from outside ``datagen`` (``datagen.render.registry.RENDERERS``): listed by
``amodal generate --help``, checked before any scene is made, and drawing a whole tiny dataset
through the command line; gone again once unregistered."""
from __future__ import annotations

import numpy as np
import pytest
from datagen_fixtures import cache_dir  # noqa: F401

import manifests
from amodal.cli import main
from datagen.render.base import Frame, Renderer
from datagen.render.registry import RENDERERS, RendererEntry
from datagen.scene import Camera, Light
from manifests.errors import ConfigError

TOY_HELP = "PyBullet's image with its green channel off"
MAX_WIDTH = 128
TINY = ["--scenes", "1", "--views", "1", "--width", "96", "--height", "72", "--objects-per-scene", "2:3",
        "--rgb-effects", "off"]


class NoGreen:
    """Draws what ``inner`` draws, green channel set to 0 (the toy's mark)."""

    def __init__(self, inner: Renderer) -> None:
        self.inner = inner

    def render(self, camera: Camera, light: Light) -> Frame:
        frame = self.inner.render(camera, light)
        rgb = frame.rgb.copy()
        rgb[..., 1] = 0
        return Frame(rgb=rgb, depth=frame.depth, labels=frame.labels)


def make_toy(config, scene, library, world_renderer) -> Renderer:
    return NoGreen(world_renderer)


def check_toy(config) -> None:
    if config.width > MAX_WIDTH:
        raise ConfigError("width", config.width, f"the toy renderer draws at most {MAX_WIDTH} px wide")


@pytest.fixture
def toy():
    """The toy renderer, registered as ``toy`` for one test."""
    RENDERERS.register("toy", RendererEntry(help=TOY_HELP, make=make_toy, check=check_toy))
    yield
    RENDERERS.unregister("toy")


def test_generate_help_lists_the_toy(toy, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert exc.value.code == 0
    assert "--renderer {pybullet,blender,toy}" in out and f"toy = {TOY_HELP}" in out
    assert 'blender = Blender Cycles' in out and '(needs: pip install ".[blender]")' in out


def test_generate_draws_with_the_toy(toy, tmp_path, cache_dir, capsys):
    common = [*TINY, "--cache", str(cache_dir)]
    assert main(["generate", "--out", str(tmp_path / "toy"), "--renderer", "toy", *common]) == 0
    assert main(["generate", "--out", str(tmp_path / "pybullet"), *common]) == 0
    assert "wrote" in capsys.readouterr().out
    toy_ds, plain = manifests.load(tmp_path / "toy"), manifests.load(tmp_path / "pybullet")
    assert toy_ds.manifest["producer"]["config"]["renderer"] == "toy" and len(toy_ds) == len(plain) == 1
    drawn, reference = toy_ds[0], plain[0]
    assert drawn.rgb.shape == (72, 96, 3) and not drawn.rgb[..., 1].any() and reference.rgb[..., 1].any()
    assert np.array_equal(drawn.rgb[..., [0, 2]], reference.rgb[..., [0, 2]])
    for name in ("depth", "visible_masks", "amodal_masks", "instance_ids"):
        assert np.array_equal(getattr(drawn, name), getattr(reference, name)), name
    assert drawn.meta == reference.meta


def test_the_toys_check_runs_before_any_scene(toy, tmp_path, cache_dir, capsys):
    out = tmp_path / "wide"
    assert main(["generate", "--out", str(out), "--renderer", "toy", *TINY, "--width", "640",
                 "--cache", str(cache_dir)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"amodal: error: --width: width=640: the toy renderer draws at most {MAX_WIDTH} px wide"
    assert not out.exists()


def test_an_unregistered_renderer_is_not_a_choice(tmp_path, capsys):
    assert "toy" not in RENDERERS
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--out", str(tmp_path / "none"), "--renderer", "toy"])
    assert exc.value.code == 2 and "invalid choice: 'toy'" in capsys.readouterr().err
