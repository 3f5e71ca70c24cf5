"""Renderers: one adapter module per backend behind the interface of :mod:`datagen.render.base`,
each named in :data:`datagen.render.registry.RENDERERS`, which the generator reads."""
