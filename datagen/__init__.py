"""Synthetic cluttered scenes buried in foam, with full amodal ground truth (``amodal generate``).

Data flow of one scene: :mod:`~datagen.compose` draws a :class:`~datagen.scene.Scene`
(objects, support, foam parameters, lights), :mod:`~datagen.builder` creates it in PyBullet,
:mod:`~datagen.physics` drops the objects, :mod:`~datagen.foam` places the foam (its surface
shaped by :mod:`~datagen.foam_surface`: heaps, or a mound burying one end of the objects),
:mod:`~datagen.cameras` samples views, a renderer (:mod:`~datagen.render`, named in
:data:`~datagen.render.registry.RENDERERS`) draws them, :mod:`~datagen.masks` adds amodal masks
and :mod:`~datagen.pipeline` turns them into ``manifests.Sample`` records (with
:mod:`~datagen.noise` and :mod:`~datagen.d435` for depth-sensor noise and
:mod:`~datagen.rgb_effects` for the colour camera's effects).

``datagen.toy_scenes`` draws numpy-only toy scenes for tests and benchmarks.

    import datagen
    datagen.run(datagen.GenerateConfig(scenes=4), "data/mine")   # what 'amodal generate' runs
"""
from manifests.lazy import lazy_exports

EXPORTS = {"GenerateConfig": "datagen.config", "run": "datagen.pipeline", "write_synthetic": "datagen.toy_scenes"}
__all__ = list(EXPORTS)
__getattr__ = lazy_exports(__name__, EXPORTS)
