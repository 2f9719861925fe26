#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Runs test_farm.py with the farm venv's pytest, or says how to make it.
python=$1 tests=$2
if ! "$python" -c "import dask, distributed, openjd, pytest, psutil" 2>/dev/null; then
    echo "FAIL: '$python' lacks dask, distributed, openjd-cli, pytest or psutil:" \
         "run scripts/farm/ensure-venv" >&2
    exit 1
fi
exec "$python" -m pytest -q -p no:cacheprovider "$tests"
