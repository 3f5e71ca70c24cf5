"""Fixtures for the test suite and the benchmarks; nothing in the product imports them.

- ``amodal.testing.source_trees``: small fake source datasets (UOAIS-Sim, OSD-amodal, BOP trees
  of generated ellipse scenes) with their ground truth, for the converters' tests and benchmarks;
- ``amodal.testing.memory``: this process's resident memory, for the memory regression tests.

They live in the installed package, not in ``tests/``, so that the benchmarks (which must not
import test modules) and the install checks can use them too.
"""
