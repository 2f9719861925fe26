#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Installs the SDK component into a temporary prefix, builds a plugin against
# it with CMake (find_package) and with pkg-config, and has gkdenoise load
# both. Nothing of the source tree is on the consumers' include path.
set -euo pipefail
build=$1 gkdenoise=$2 here=$(cd "$(dirname "$0")" && pwd)
source=$here/../denoise/out_of_tree_plugin.c
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" --component sdk >/dev/null
for f in include/gkdenoise/filter_plugin.h include/gkdenoise/plugin_sdk/plugin_job.h; do
    [ -f "$prefix/$f" ] || { echo "FAIL: the SDK install lacks $f"; exit 1; }
done

cmake -S "$here/consumer" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" \
    -DPLUGIN_SOURCE="$source" >/dev/null
cmake --build "$work/cmake" >/dev/null

mkdir "$work/pc"
cflags=$(PKG_CONFIG_PATH=$prefix/lib/pkgconfig pkg-config --cflags gkdenoise-plugin-sdk)
case $cflags in *"$prefix"*) ;; *) echo "FAIL: pkg-config gives '$cflags'"; exit 1;; esac
cc -shared -fPIC -fvisibility=hidden $cflags -DTEST_PLUGIN_NAME='"sdk_pc"' \
    -DTEST_PLUGIN_API_VERSION=GKD_FILTER_API_VERSION "$source" -o "$work/pc/sdk_pc.so"

listed=$(GKDENOISE_PLUGIN_PATH="$work/cmake/plugins:$work/pc" "$gkdenoise" --list-filters)
for name in sdk_tiny sdk_pc; do
    grep -q "^ *$name\b" <<<"$listed" || { echo "FAIL: gkdenoise did not load $name:"; echo "$listed"; exit 1; }
done
echo "ok: plugins built against the installed SDK (CMake and pkg-config) load"
