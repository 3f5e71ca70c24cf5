"""The ``amodal`` command line: a thin layer over datagen, converters, manifests and lacnet."""
