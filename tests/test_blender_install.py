"""Without bpy, the Blender renderer says how to install it: run in a subprocess whose import
system refuses ``bpy`` (a finder on ``sys.meta_path``), which is what a missing wheel looks like."""
from __future__ import annotations

from blender_fixtures import run_without_bpy


def test_require_bpy_names_the_install_command():
    result = run_without_bpy("""
        from datagen.render.blender_render import require_bpy
        from manifests.errors import InputError
        try:
            require_bpy()
        except InputError as err:
            print(err)
            raise SystemExit(3)
    """)
    assert result.returncode == 3, result.stderr
    message = result.stdout.strip()
    assert 'pip install ".[blender]"' in message and "bpy" in message
    assert "\n" not in message
