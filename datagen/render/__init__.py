"""Renderers: one adapter module per backend behind the interface of :mod:`datagen.render.base`."""
