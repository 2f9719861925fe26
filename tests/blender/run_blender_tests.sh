#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# ctest's driver for the Blender extension's test (tests/blender/test_blender_addon.py).
#
#   run_blender_tests.sh GKRENDER GKDENOISE SOURCE_DIR
#
# Finds a Python that imports bpy: $GK_BPY_PYTHON, else SOURCE_DIR/.venv-interop/bin/python
# (the venv of docs/interop.md). Without one it exits 77, which ctest reads as
# skipped (SKIP_RETURN_CODE), so a machine without bpy neither passes nor fails it.
set -u
gkrender=$1 gkdenoise=$2 source_dir=$3
skip=77

candidates=()
[[ -n ${GK_BPY_PYTHON:-} ]] && candidates+=("$GK_BPY_PYTHON")
candidates+=("$source_dir/.venv-interop/bin/python")

python=
for candidate in "${candidates[@]}"; do
    if [[ -x $candidate ]] && "$candidate" -c "import bpy" >/dev/null 2>&1; then
        python=$candidate
        break
    fi
done
if [[ -z $python ]]; then
    echo "skipped: bpy is not installed (pip install bpy==4.2.0 numpy OpenEXR into" \
         "$source_dir/.venv-interop, see docs/interop.md, or set GK_BPY_PYTHON to a" \
         "Python that has it); looked at: ${candidates[*]}"
    exit $skip
fi

echo "using $python"
export GK_GKRENDER_BIN=$gkrender GK_GKDENOISE_BIN=$gkdenoise
# Blender's own log lines (render progress, "Saved:") are noise in a test log.
"$python" "$source_dir/tests/blender/test_blender_addon.py" -v 2>&1 |
    grep --line-buffered -v -E '^(Fra:|Saved:|Time:|gkdenoise: frame )'
exit "${PIPESTATUS[0]}"
