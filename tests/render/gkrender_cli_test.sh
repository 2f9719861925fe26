#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# gkrender's command line: clear errors, non-zero exits, no half-written files,
# and `oiiotool --flatten` of the deep output reproducing the flat beauty.
set -u
gkrender=$1
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
failures=0
expect_error() {  # expect_error "pattern" args...
    local pattern=$1; shift
    if "$gkrender" "$@" >"$work/out" 2>&1; then
        echo "FAIL: gkrender $* succeeded"; failures=$((failures + 1)); return
    fi
    if ! grep -q -- "$pattern" "$work/out"; then
        echo "FAIL: gkrender $*: message lacks '$pattern':"; cat "$work/out"; failures=$((failures + 1))
    fi
}
# --help: exits 0, lists every layer (here the last of each kind), fits 80 columns.
if ! "$gkrender" --help >"$work/help" 2>&1; then
    echo "FAIL: gkrender --help exited non-zero"; failures=$((failures + 1))
fi
for layer in 'guide_indirect.{R,G,B}' 'optical_depth.Y' 'motion_next.{X,Y}'; do
    grep -qF -- "$layer" "$work/help" || { echo "FAIL: --help lacks $layer"; failures=$((failures + 1)); }
done
if awk 'length > 80 { print "FAIL: --help line " NR " is " length " columns: " $0; bad = 1 } END { exit !bad }' "$work/help"; then
    failures=$((failures + 1))
fi
expect_error "did you mean '--spp'" --sp 4 -o "$work/a.exr"
expect_error "no output" --scene cloud
expect_error "unknown built-in scene 'clod'" --scene clod -o "$work/a.exr"
expect_error "cannot open scene file" --scene "$work/none.json" -o "$work/a.exr"
expect_error "--res expects WxH" --res 40 -o "$work/a.exr"
expect_error "--spp expects an integer" --spp 0 -o "$work/a.exr"
expect_error "not writable\|does not exist" --res 8x8 --spp 1 -o /nonexistent/dir/a.exr
expect_error "'zipp' is not an EXR compression; did you mean 'zip'" --compression zipp --res 8x8 --spp 1 -o "$work/a.exr"
expect_error "--seed expects an integer in 0..2147483647, not '99999999999'" --seed 99999999999 -o "$work/a.exr"
expect_error "--threads expects an integer" --threads 99999999999 -o "$work/a.exr"
expect_error "needs about .* GB" --res 65536x65536 -o "$work/a.exr"
expect_error "no deep image or preview" --guides-only --res 8x8 --spp 1 -o "$work/a.exr" --deep "$work/d.exr"
expect_error "leave nothing to write" --guides-only --no-guides --res 8x8 --spp 1 -o "$work/a.exr"
expect_error "without '.'" --guides-only --layer-prefix View.Layer --res 8x8 --spp 1 -o "$work/a.exr"
expect_error "no frame wildcard" --frames 1-3 --res 8x8 --spp 1 -o "$work/a.exr"
expect_error "is a shot (frames 1-48)" --scene cloud-anim --res 8x8 --spp 1 -o "$work/a.exr"
expect_error "--frames: frame range 'x' is not like" --frames x --res 8x8 --spp 1 -o "$work/a.####.exr"
expect_error "unexpected argument 'stray'" stray -o "$work/a.exr"
expect_error "--spp needs a value" --spp
echo '{"medium": {"vdb": "seq.####.vdb"}, "render": {"frames": "1-2"}}' >"$work/seq.json"
"$gkrender" --write-vdb "$work/seq.0001.vdb" -q || { echo "FAIL: --write-vdb"; failures=$((failures + 1)); }
expect_error "frame 2 needs the VDB '.*seq.0002.vdb'" --scene "$work/seq.json" --res 8x8 --spp 1 -o "$work/a.####.exr"
[ -e "$work/a.0001.exr" ] && { echo "FAIL: frame 1 written before frame 2's VDB was found missing"; failures=$((failures + 1)); }
[ -e "$work/a.exr" ] && { echo "FAIL: an output was left behind"; failures=$((failures + 1)); }

"$gkrender" --scene cloud --res 24x24 --spp 4 -q -o "$work/flat.exr" --deep "$work/deep.exr" \
    || { echo "FAIL: render"; exit 1; }
ls -a "$work" | grep -q '\.tmp' && { echo "FAIL: temporary left behind"; failures=$((failures + 1)); }
if command -v oiiotool >/dev/null; then
    # Relative difference |flatten - flat| / (flat + 1e-3) must stay below 1e-3.
    oiiotool "$work/deep.exr" --flatten --ch R,G,B -o "$work/flattened.exr"
    oiiotool "$work/flattened.exr" "$work/flat.exr" --ch R,G,B --sub --abs \
        "$work/flat.exr" --ch R,G,B --addc 1e-3 --div -o "$work/rel.exr"
    max=$(oiiotool "$work/rel.exr" --printstats 2>&1 | awk '/Stats Max:/ {m=$3; for(i=4;i<=6;i++) if ($i>m) m=$i; print m; exit}')
    awk -v m="$max" 'BEGIN { exit !(m != "" && m < 1e-3) }' || { echo "FAIL: deep flatten differs (max rel $max)"; failures=$((failures + 1)); }
else
    echo "FAIL: oiiotool not found (install openimageio-tools)"; failures=$((failures + 1))
fi
# More threads than cores are not started (4096 took over 180 s on 2 cores,
# the guides' sweeps starting a parallel loop per step over all of them);
# any thread count gives the same image.
if timeout 60 "$gkrender" --scene cloud --res 16x16 --spp 1 --threads 4096 -q -o "$work/t4096.exr" &&
   "$gkrender" --scene cloud --res 16x16 --spp 1 --threads 1 -q -o "$work/t1.exr"; then
    if command -v oiiotool >/dev/null && ! oiiotool "$work/t4096.exr" "$work/t1.exr" --diff --fail 0 --warn 0 >/dev/null; then
        echo "FAIL: --threads 4096 and --threads 1 differ"; failures=$((failures + 1))
    fi
else
    echo "FAIL: --threads 4096 did not finish within 60 s"; failures=$((failures + 1))
fi
# The guides are written by default, and --no-guides leaves exactly them out.
"$gkrender" --scene cloud --res 8x8 --spp 2 -q --no-guides -o "$work/noguides.exr" \
    || { echo "FAIL: render --no-guides"; exit 1; }
if command -v oiiotool >/dev/null; then
    with=$(oiiotool --info -v "$work/flat.exr" | grep 'channel list')
    without=$(oiiotool --info -v "$work/noguides.exr" | grep 'channel list')
    for layer in guide_direct guide_indirect optical_depth; do
        grep -q "$layer\." <<<"$with" || { echo "FAIL: no $layer in a default render"; failures=$((failures + 1)); }
        grep -q "$layer\." <<<"$without" && { echo "FAIL: $layer written with --no-guides"; failures=$((failures + 1)); }
    done
    grep -q "direct_a\.R" <<<"$without" || { echo "FAIL: --no-guides dropped the half buffers"; failures=$((failures + 1)); }
fi
# --guides-only traces no light and gives the mask of a full render, bit for
# bit: the same camera rays, the same surface probe.
"$gkrender" --scene cloud --res 24x24 --spp 4 -q --guides-only -o "$work/guides.exr" \
    || { echo "FAIL: render --guides-only"; exit 1; }
if command -v oiiotool >/dev/null; then
    list=$(oiiotool --info -v "$work/guides.exr" | grep 'channel list')
    grep -qE "[ ,](direct|indirect|beauty_a)\.R|list: R," <<<"$list" && { echo "FAIL: --guides-only wrote light: $list"; failures=$((failures + 1)); }
    oiiotool "$work/guides.exr" --ch mask.Y,gradient.X,depth.Z "$work/flat.exr" --ch mask.Y,gradient.X,depth.Z \
        --diff >"$work/diff" 2>&1 || { echo "FAIL: --guides-only mask differs from a full render"; cat "$work/diff"; failures=$((failures + 1)); }
fi
# --camera-from takes the camera from OpenEXR's worldToCamera and worldToNDC,
# which gkrender writes too: a scene with a camera of its own, given
# guides.exr's, sees the cloud as guides.exr does, and without it does not.
"$gkrender" --write-vdb "$work/cloud.vdb" -q || { echo "FAIL: --write-vdb cloud"; failures=$((failures + 1)); }
echo '{"medium": {"vdb": "cloud.vdb"}, "camera": {"position": [2.5, 1, 1.5], "target": [0, 0, 0], "fov": 55, "resolution": [20, 20]}}' >"$work/other.json"
"$gkrender" --scene "$work/other.json" --camera-from "$work/guides.exr" --spp 4 -q --guides-only -o "$work/borrowed.exr" \
    || { echo "FAIL: render --camera-from"; failures=$((failures + 1)); }
"$gkrender" --scene "$work/other.json" --res 24x24 --spp 4 -q --guides-only -o "$work/own.exr" \
    || { echo "FAIL: render the other camera"; failures=$((failures + 1)); }
if command -v oiiotool >/dev/null; then
    oiiotool --fail 1e-3 "$work/guides.exr" --ch mask.Y,depth.Z "$work/borrowed.exr" --ch mask.Y,depth.Z --diff >"$work/diff" 2>&1 \
        || { echo "FAIL: --camera-from guides.exr does not see what guides.exr saw"; cat "$work/diff"; failures=$((failures + 1)); }
    oiiotool --fail 1e-3 "$work/guides.exr" --ch mask.Y "$work/own.exr" --ch mask.Y --diff >/dev/null 2>&1 \
        && { echo "FAIL: the scene's own camera sees what guides.exr saw: the test shows nothing"; failures=$((failures + 1)); }
fi
oiiotool --pattern constant:color=0.5 8x8 3 -o "$work/nocamera.exr" 2>/dev/null
expect_error "'$work/nocamera.exr' has no worldToCamera in its header" --camera-from "$work/nocamera.exr" --spp 1 -o "$work/a.exr"
expect_error "cannot read '$work/none.exr'" --camera-from "$work/none.exr" --spp 1 -o "$work/a.exr"
expect_error "--res and --camera-from both set the image size" --camera-from "$work/guides.exr" --res 8x8 -o "$work/a.exr"
expect_error "has a frame wildcard, but the scene is a still" --camera-from "$work/shot.####.exr" --spp 1 -o "$work/a.exr"
[ -e "$work/a.exr" ] && { echo "FAIL: --camera-from error left an output behind"; failures=$((failures + 1)); }
# A frame rendered alone is the same frame of the sequence, bit for bit, and
# the frames of a shot carry their number and the motion layers.
"$gkrender" --scene cloud-anim --frames 1-3 --res 16x16 --spp 2 -q -o "$work/shot.####.exr" \
    || { echo "FAIL: render a shot"; exit 1; }
"$gkrender" --scene cloud-anim --frames 2 --res 16x16 --spp 2 -q -o "$work/alone.####.exr" \
    || { echo "FAIL: render one frame"; exit 1; }
if command -v oiiotool >/dev/null; then
    oiiotool "$work/alone.0002.exr" "$work/shot.0002.exr" --diff >"$work/diff" 2>&1 \
        || { echo "FAIL: frame 2 alone differs from frame 2 of the shot"; cat "$work/diff"; failures=$((failures + 1)); }
    oiiotool "$work/shot.0001.exr" --ch R,G,B "$work/shot.0002.exr" --ch R,G,B --diff >/dev/null 2>&1 \
        && { echo "FAIL: frames 1 and 2 are identical"; failures=$((failures + 1)); }
    info=$(oiiotool --info -v "$work/shot.0003.exr")
    grep -q "gkrender:frame: 3" <<<"$info" || { echo "FAIL: no gkrender:frame in frame 3"; failures=$((failures + 1)); }
    grep -q "motion_prev.X" <<<"$info" || { echo "FAIL: no motion layers in a shot"; failures=$((failures + 1)); }
    oiiotool --info -v "$work/flat.exr" | grep -q "motion_prev" && { echo "FAIL: motion layers in a still"; failures=$((failures + 1)); }
fi
# In a shot, each frame's file is that frame's camera: the guides of frame 2,
# motion included, from the cameras of the shot's own files.
"$gkrender" --scene cloud-anim --frames 1-3 --res 16x16 --spp 2 -q --guides-only -o "$work/own.####.exr" \
    || { echo "FAIL: guides of a shot"; failures=$((failures + 1)); }
"$gkrender" --scene cloud-anim --frames 1-3 --camera-from "$work/shot.####.exr" --spp 2 -q --guides-only \
    -o "$work/borrowed.####.exr" || { echo "FAIL: guides of a shot --camera-from"; failures=$((failures + 1)); }
if command -v oiiotool >/dev/null; then
    oiiotool --fail 1e-3 "$work/own.0002.exr" --ch mask.Y,depth.Z,motion_prev.X,motion_prev.Y,motion_next.X,motion_next.Y \
        "$work/borrowed.0002.exr" --ch mask.Y,depth.Z,motion_prev.X,motion_prev.Y,motion_next.X,motion_next.Y \
        --diff >"$work/diff" 2>&1 || { echo "FAIL: frame 2's guides differ with --camera-from shot.####.exr"; cat "$work/diff"; failures=$((failures + 1)); }
fi
[ $failures -eq 0 ] && echo "gkrender command line: all checks passed"
exit $failures
