"""The renderers the generator can draw with: :data:`RENDERERS`, ``name ->`` :class:`RendererEntry`.

``GenerateConfig.renderer`` (``amodal generate --renderer NAME``) names an entry: the generator
checks the config with the entry's ``check`` before anything is made, and per scene calls its
``make(config, scene, library, world_renderer)`` for the :class:`~datagen.render.base.Renderer`
of the settled scene; ``world_renderer`` is the PyBullet renderer of the world built from the
scene, which also draws the amodal masks whichever renderer draws the image. The command line
lists the entries (with their ``help``) as the choices of ``--renderer``.

A plug-in registers its own (``RENDERERS.register("mine", RendererEntry(...))``) before the
generator or the command line is run. Worker processes (``workers`` > 1) are spawned afresh and
import only this module's entries, so a renderer registered at run time draws with one worker.

Nothing here imports a backend: an entry imports its renderer's module when it is used, so that
the command line starts without PyBullet or Blender.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from manifests.errors import ConfigError
from manifests.registry import Registry

if TYPE_CHECKING:
    from datagen.assets import Library
    from datagen.render.base import Renderer
    from datagen.render.pybullet_render import PyBulletRenderer
    from datagen.scene import Scene

DEFAULT_RENDERER = "pybullet"


class RenderSettings(Protocol):
    """The fields of the generator's config (:class:`datagen.config.GenerateConfig`) that the
    built-in renderers read: Cycles' paths per pixel and denoising."""

    samples: int
    denoise: bool


def no_check(config: RenderSettings) -> None:
    """The check of a renderer that takes the config as it is."""


@dataclass(frozen=True)
class RendererEntry:
    """One renderer: ``help`` (one line for ``--help``), ``make`` (its renderer of a settled scene),
    ``check`` (raises ``manifests.errors.InputError`` for a config it cannot render with; run before
    any scene is made) and ``extra`` (the pip extra it needs, ``pip install ".[EXTRA]"``; None: none)."""

    help: str
    make: Callable[[RenderSettings, Scene, Library, PyBulletRenderer], Renderer]
    check: Callable[[RenderSettings], None] = no_check
    extra: str | None = None


def pybullet_renderer(config: RenderSettings, scene: Scene, library: Library,
                      world_renderer: PyBulletRenderer) -> Renderer:
    """PyBullet's: the renderer of the world built from the scene, as it is."""
    return world_renderer


def blender_renderer(config: RenderSettings, scene: Scene, library: Library,
                     world_renderer: PyBulletRenderer) -> Renderer:
    """Blender's, made from the scene description alone with the config's Cycles settings."""
    from datagen.render.blender_render import BlenderConfig, BlenderRenderer
    return BlenderRenderer(scene, library, BlenderConfig(samples=config.samples, denoise=config.denoise))


def check_blender(config: RenderSettings) -> None:
    """Cycles needs a path per pixel at least, and ``bpy`` (with OpenImageDenoise to denoise)."""
    if config.samples < 1:
        raise ConfigError("samples", config.samples, "need >= 1")
    from datagen.render.blender_render import require_bpy
    require_bpy(config.denoise)


RENDERERS: Registry[RendererEntry] = Registry("renderer")
RENDERERS.register(DEFAULT_RENDERER, RendererEntry(help="PyBullet's CPU TinyRenderer (fast)", make=pybullet_renderer))
RENDERERS.register("blender", RendererEntry(
    help="Blender Cycles path tracing on the CPU, photorealistic light and materials, same geometry and masks",
    make=blender_renderer, check=check_blender, extra="blender"))
