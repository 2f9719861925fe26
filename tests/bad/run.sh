#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Runs the bad-input corpus (testdata/bad/cases.txt) through both programs.
# Each case must exit non-zero and below 128 (no crash, no abort), print an
# error that matches its message, and leave nothing in the work folder.
set -u
gkrender=$1 gkdenoise=$2 bad=$3
work=$(mktemp -d); gen=$(mktemp -d); trap 'rm -rf "$work" "$gen"' EXIT

# The binary cases, made here rather than committed.
"$gkrender" --res 12x12 --spp 2 -q -o "$gen/small.exr" || { echo "FAIL: render"; exit 1; }
head -c 2000 "$gen/small.exr" >"$gen/truncated.exr"
for half in a b; do
    "$gkrender" --res 12x12 --spp 2 -q --sample-half $half -o "$gen/small.$half.gkhalf" ||
        { echo "FAIL: half render $half"; exit 1; }
done
head -c 3000 "$gen/small.a.gkhalf" >"$gen/truncated.a.gkhalf"
cp "$gen/small.exr" "$gen/shot.0001.exr"; cp "$gen/small.exr" "$gen/shot.0002.exr"
: >"$gen/empty.exr"
echo "not an image" >"$gen/text.exr"
oiiotool --pattern constant:color=0.5,0.5,0.5 16x16 3 -d float -o "$gen/plain_rgb.exr"
cp "$bad/../cloud.vdb" "$gen/truncated.vdb"
truncate -s $(( $(stat -c %s "$gen/truncated.vdb") / 2 )) "$gen/truncated.vdb"
echo '{"medium": {"vdb": "truncated.vdb"}}' >"$gen/truncated_vdb.json"
mkfifo "$gen/fifo.exr" "$gen/fifo.json"
echo old >"$gen/readonly.exr"; chmod 444 "$gen/readonly.exr"
ln -s "$gen/no_such_dir/missing.exr" "$gen/dangling.exr"
mkdir "$gen/folder.vdb"; echo '{"medium": {"vdb": "folder.vdb"}}' >"$gen/folder_vdb.json"
cloud=$(cd "$bad/.." && pwd)/cloud.vdb
deep=$(printf '[%.0s' {1..60000})$(printf ']%.0s' {1..60000})
echo "{\"camera\": {\"fov\": $deep}}" >"$gen/deep_nesting.json"
long=$(head -c 10000000 /dev/zero | tr '\0' g)
echo "{\"medium\": {\"vdb\": \"$cloud\", \"grid\": \"$long\"}}" >"$gen/long_grid.json"
echo "{\"medium\": {\"vdb\": \"$cloud\", \"$long\": 1}}" >"$gen/long_key.json"
truncate -s 65M "$gen/huge_scene.json"
suns=$(printf '{"type": "directional", "direction": [0, 0, -1]},%.0s' {1..1025})
echo "{\"medium\": {\"vdb\": \"$cloud\"}, \"lights\": [${suns%,}]}" >"$gen/many_lights.json"

failures=0 cases=0
while IFS= read -r line; do
    [[ -z "$line" || "$line" == \#* ]] && continue
    program=$(sed 's/ *|.*//' <<<"$line")
    args=$(awk -F' [|] ' '{print $2}' <<<"$line")
    message=$(awk -F' [|] ' '{print $3}' <<<"$line")
    args=${args//@BAD@/$bad}; args=${args//@WORK@/$work}; args=${args//@GEN@/$gen}
    case $program in gkrender) bin=$gkrender ;; gkdenoise) bin=$gkdenoise ;; *)
        echo "FAIL: unknown program in: $line"; failures=$((failures + 1)); continue ;; esac
    cases=$((cases + 1))
    # shellcheck disable=SC2086  # the arguments are words
    "$bin" $args >"$gen/log" 2>&1 </dev/null
    status=$?
    problem=""
    if [ $status -eq 0 ]; then problem="exit status 0"
    elif [ $status -ge 128 ]; then problem="crashed (status $status)"
    elif ! grep -q "error\|gkrender:" "$gen/log"; then problem="no error message"
    elif ! grep -qE -- "$message" "$gen/log"; then problem="message lacks /$message/"
    elif [ -n "$(ls -A "$work")" ]; then problem="left files: $(ls -A "$work")"
    fi
    if [ -n "$problem" ]; then
        echo "FAIL: $program $args: $problem"; sed 's/^/    /' "$gen/log"
        failures=$((failures + 1))
    fi
    rm -rf "${work:?}"/* "$work"/.[!.]* 2>/dev/null
done <"$bad/cases.txt"
echo "bad inputs: $cases cases, $failures failed"
[ $cases -ge 40 ] || { echo "FAIL: fewer than 40 cases"; exit 1; }
exit $failures
