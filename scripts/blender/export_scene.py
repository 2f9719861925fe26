# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Writes a gkrender scene file (docs/scene-format.md) from a Blender scene.

Run inside Blender:
    blender --background shot.blend --python scripts/blender/export_scene.py -- shot.json
or with the bpy module from PyPI (Blender 4.2 LTS):
    python scripts/blender/export_scene.py shot.blend shot.json [--object Cloud]

The exporter itself lives in the Blender extension
(gkdenoise_blender/export_scene.py), which must be self-contained; this
shim keeps the old command and `import export_scene` (bench/interop) working.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from gkdenoise_blender.export_scene import (  # noqa: E402,F401
    ExportError, export_scene, main, write_scene)

if __name__ == "__main__":
    main(sys.argv[1:])
