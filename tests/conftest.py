"""Shared pytest set-up: make the tests folder importable (fixture modules, spawned workers)."""
import os
import sys

TESTS = os.path.dirname(__file__)
sys.path.insert(0, TESTS)
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [TESTS, os.environ.get("PYTHONPATH")]))
