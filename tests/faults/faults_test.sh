#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Faults, through the real programs: a full disk (ulimit -f makes writes past
# the limit fail, as ENOSPC does) for each format we write, SIGTERM, SIGINT
# and SIGKILL during a write, SIGINT during a render (once, and twice), two
# processes writing one shot's folder, and gkrender's outputs landing all or
# none. Each must end with a clear error, a non-zero status, the old file
# intact and no temporary left behind.
set -u
gkrender=$1 gkdenoise=$2
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
no_temporaries() {
    if ls -a "$work" | grep -q '\.tmp'; then fail "$1: temporary left: $(ls -a "$work" | grep '\.tmp')"; fi
}

"$gkrender" --scene cloud --res 48x48 --spp 2 -q -o "$work/in.exr" || { echo "FAIL: render"; exit 1; }
# A noisy 21-channel image that takes about a second to write.
oiiotool --pattern noise 768x768 21 -d float -o "$work/big.exr" || { echo "FAIL: oiiotool"; exit 1; }

# --- a full disk, for every format: the old file stays, exit non-zero ----
for ext in exr png tif jpg; do
    echo old >"$work/full.$ext"
    (trap '' XFSZ; ulimit -f 8; exec "$gkdenoise" -q "$work/big.exr" --ch R,G,B -d uint8 -o "$work/full.$ext") \
        >"$work/log" 2>&1 && fail "gkdenoise -o full.$ext succeeded on a full disk"
    grep -q "cannot write\|did not finish" "$work/log" || { fail "full.$ext: no clear message"; cat "$work/log"; }
    [ "$(cat "$work/full.$ext")" = old ] || fail "full.$ext: the old file was replaced"
    no_temporaries "gkdenoise full.$ext"
done
# Without the trap a write past the limit raises SIGXFSZ, which kills the
# writer: it dies of it, and its temporary goes with it.
echo old >"$work/xfsz.exr"
(ulimit -f 8; exec "$gkdenoise" -q "$work/big.exr" -o "$work/xfsz.exr") >"$work/log" 2>&1
status=$?
[ $status -eq $((128 + $(kill -l XFSZ))) ] || fail "SIGXFSZ: status $status, not death by SIGXFSZ"
[ "$(cat "$work/xfsz.exr")" = old ] || fail "SIGXFSZ: the old file was replaced"
no_temporaries "SIGXFSZ"
echo old >"$work/preview.png"; echo old >"$work/flat.exr"
(trap '' XFSZ; ulimit -f 30; exec "$gkrender" --scene cloud --res 160x160 --spp 1 --no-guides -q \
    -o "$work/flat.exr" --preview "$work/preview.png") >"$work/log" 2>&1 \
    && fail "gkrender succeeded on a full disk"
grep -q "cannot write '.*flat.exr'" "$work/log" || { fail "gkrender full disk: no clear message"; cat "$work/log"; }
[ "$(cat "$work/flat.exr")" = old ] || fail "gkrender full disk: the old flat file was replaced"
[ "$(cat "$work/preview.png")" = old ] || fail "gkrender full disk: the old preview was replaced"
no_temporaries "gkrender full disk"

# --- what is at the output's name -----------------------------------------
# A symlink is written through: its target gets the image, the link stays.
echo old >"$work/target.exr"; ln -s target.exr "$work/link.exr"
"$gkdenoise" -q "$work/in.exr" -o "$work/link.exr" || fail "writing through a symlink"
[ -L "$work/link.exr" ] || fail "the output symlink was replaced by a file"
oiiotool --info "$work/target.exr" >/dev/null 2>&1 || fail "the symlink's target is not the image"
# A hard link is replaced by a new file; the other name keeps the old one.
echo old >"$work/linked.exr"; ln "$work/linked.exr" "$work/other_name.exr"
"$gkdenoise" -q "$work/in.exr" -o "$work/linked.exr" || fail "writing over a hard link"
[ "$(cat "$work/other_name.exr")" = old ] || fail "a hard link's other name was rewritten"
# A name of 250 bytes is valid, though its temporary's would pass NAME_MAX.
long=$(printf 'n%.0s' {1..246}).exr
"$gkdenoise" -q "$work/in.exr" -o "$work/$long" && [ -e "$work/$long" ] \
    || fail "a 250-byte output name"
# Two outputs of one run whose long names differ only where the temporaries'
# names are cut: each gets its own temporary, and lands as itself.
stem=$(printf 'm%.0s' {1..240})
"$gkrender" --scene cloud --res 8x8 --spp 1 -q -o "$work/${stem}_flat.exr" \
    --deep "$work/${stem}_deep.exr" || fail "two long output names"
oiiotool --info "$work/${stem}_deep.exr" 2>/dev/null | grep -q deep \
    || fail "two long output names: the deep file is not deep"
oiiotool --info "$work/${stem}_flat.exr" 2>/dev/null | grep -q deep \
    && fail "two long output names: the flat file is deep"
no_temporaries "outputs over links"

# --- SIGTERM, SIGINT and SIGQUIT during a write remove the temporary -----
for signal in TERM INT QUIT; do
    # A background job of a script starts with SIGINT and SIGQUIT ignored;
    # restore them.
    env --default-signal=INT,QUIT "$gkdenoise" -q "$work/big.exr" -o "$work/sig_$signal.exr" &
    pid=$!
    for _ in $(seq 1 500); do ls -a "$work" | grep -q "\.sig_$signal\.tmp" && break; sleep 0.01; done
    if ls -a "$work" | grep -q "\.sig_$signal\.tmp"; then
        kill -$signal $pid; wait $pid; status=$?
        [ $status -ne 0 ] || fail "SIG$signal: exit status 0"
        no_temporaries "SIG$signal"
        [ -e "$work/sig_$signal.exr" ] && fail "SIG$signal: an output appeared"
    else
        wait $pid; fail "SIG$signal: the write ended before a temporary was seen"
    fi
done

# Waits (up to 20 s) until process $1 has a SIGINT handler (bit 2 of SigCgt).
catches_sigint() {
    for _ in $(seq 1 200); do
        mask=$(sed -n 's/^SigCgt:\s*//p' "/proc/$1/status" 2>/dev/null)
        [ -n "$mask" ] && (( (16#$mask >> 1) & 1 )) && return 0
        sleep 0.1
    done
}

# --- SIGINT during a render: what was rendered is written, with its true spp
# Stopped a second into it, a render of 2^20 spp writes the passes it finished,
# exit 130; re-rendered at the spp it reports, it must match bit for bit.
env --default-signal=INT "$gkrender" --scene cloud --res 24x24 --spp 1048576 --no-guides -q \
    -o "$work/stopped.exr" 2>"$work/log" &
pid=$!
catches_sigint $pid; sleep 1
kill -INT $pid; wait $pid; status=$?
[ $status -eq 130 ] || fail "SIGINT during a render: exit status $status, not 130"
grep -q "interrupted after [0-9]* of 1048576 samples per pixel" "$work/log" \
    || { fail "SIGINT during a render: no clear message"; cat "$work/log"; }
spp=$(oiiotool --info -v "$work/stopped.exr" 2>/dev/null | sed -n 's/.*gkrender:spp: \([0-9]*\)$/\1/p')
requested=$(oiiotool --info -v "$work/stopped.exr" 2>/dev/null | sed -n 's/.*gkrender:spp_requested: \([0-9]*\)$/\1/p')
if [ -n "$spp" ] && [ "$spp" -ge 1 ] && [ "$spp" -lt 1048576 ] && [ "$requested" = 1048576 ]; then
    "$gkrender" --scene cloud --res 24x24 --spp "$spp" --no-guides -q -o "$work/whole.exr" \
        || fail "re-render at $spp spp"
    idiff -fail 0 -warn 0 "$work/stopped.exr" "$work/whole.exr" >"$work/log" 2>&1 \
        || { fail "SIGINT during a render: the image is not that of $spp spp"; cat "$work/log"; }
else
    fail "SIGINT during a render: gkrender:spp '$spp', gkrender:spp_requested '$requested'"
fi
no_temporaries "SIGINT during a render"

# --- SIGINT while the scene loads: the frame renders a pass and is written
# A shot of 200k camera keys takes about a second to read.
awk 'BEGIN { printf "{\"camera\": {\"keys\": ["
             for (k = 1; k <= 200000; ++k) printf "%s{\"frame\": %d, \"position\": [0, %g, 4]}", (k > 1 ? ", " : ""), k, (k % 7) * 0.1
             printf "]}, \"medium\": {\"type\": \"homogeneous\"}}\n" }' >"$work/long_shot.json"
env --default-signal=INT "$gkrender" --scene "$work/long_shot.json" --frames 5 --res 8x8 \
    --spp 1048576 --no-guides -q -o "$work/loading.exr" 2>"$work/log" &
pid=$!
# Not catches_sigint: the signal must come while the keys are still read,
# whether or not a handler is there yet.
sleep 0.5
if grep -q '^State:\s*[RS]' "/proc/$pid/status" 2>/dev/null; then
    kill -INT $pid; wait $pid; status=$?
    [ $status -eq 130 ] || fail "SIGINT while loading: exit status $status, not 130"
    [ -e "$work/loading.exr" ] || { fail "SIGINT while loading: nothing was written"; cat "$work/log"; }
else
    wait $pid; fail "SIGINT while loading: the process was gone before the signal"
fi
no_temporaries "SIGINT while loading"

# --- SIGINT during --write-vdb of a shot: the file in progress is finished,
# and the run stops there with 130
env --default-signal=INT "$gkrender" --scene cloud-anim --frames 1-48 -q \
    --write-vdb "$work/export.####.vdb" 2>"$work/log" &
pid=$!
catches_sigint $pid; sleep 0.5
kill -INT $pid; wait $pid; status=$?
exported=$(ls "$work" | grep -c '^export\.[0-9]*\.vdb$')
[ $status -eq 130 ] || fail "SIGINT during --write-vdb: exit status $status, not 130"
[ "$exported" -lt 48 ] || fail "SIGINT during --write-vdb: all 48 frames were exported"
no_temporaries "SIGINT during --write-vdb"

# --- a second SIGINT ends the render at once, writing nothing ------------
env --default-signal=INT "$gkrender" --scene cloud --res 24x24 --spp 1048576 --no-guides -q \
    -o "$work/quit.exr" 2>"$work/log" &
pid=$!
catches_sigint $pid; sleep 1
kill -INT $pid
for _ in $(seq 1 200); do grep -q "finishing the pass" "$work/log" && break; sleep 0.01; done
kill -INT $pid; wait $pid; status=$?
[ $status -ne 0 ] || fail "a second SIGINT: exit status 0"
[ -e "$work/quit.exr" ] && fail "a second SIGINT: an output was written"
grep -q "wrote what was rendered" "$work/log" && fail "a second SIGINT: the render went on to write"
no_temporaries "a second SIGINT"

# --- kill -9 during a write: the old file stays whole ---------------------
# Nothing can remove the temporary of a killed process; it keeps a hidden
# name (.NAME.tmpPID-N.ext) and never replaces the output.
echo old >"$work/killed.exr"
"$gkdenoise" -q "$work/big.exr" -o "$work/killed.exr" &
pid=$!
for _ in $(seq 1 500); do ls -a "$work" | grep -q "\.killed\.tmp" && break; sleep 0.01; done
if ls -a "$work" | grep -q "\.killed\.tmp"; then
    kill -9 $pid; wait $pid
    [ "$(cat "$work/killed.exr")" = old ] || fail "kill -9: the old file was replaced"
    rm -f "$work"/.killed.tmp*
else
    wait $pid; fail "kill -9: the write ended before a temporary was seen"
fi

# --- a full disk under --write-vdb: OpenVDB does not report it; the reread does
echo old >"$work/grid.vdb"
(trap '' XFSZ; ulimit -f 8; exec "$gkrender" --scene cloud -q --write-vdb "$work/grid.vdb") \
    >"$work/log" 2>&1 && fail "--write-vdb succeeded on a full disk"
grep -q "cannot write '.*grid.vdb'" "$work/log" || { fail "--write-vdb full disk: no clear message"; cat "$work/log"; }
[ "$(cat "$work/grid.vdb")" = old ] || fail "--write-vdb full disk: the old file was replaced"
no_temporaries "--write-vdb full disk"

# --- two processes writing different frames into one folder ---------------
mkdir "$work/shot"
"$gkrender" --scene cloud-anim --res 16x16 --spp 1 --no-guides -q --frames 1-3 -o "$work/shot/f.####.exr" &
first=$!
"$gkrender" --scene cloud-anim --res 16x16 --spp 1 --no-guides -q --frames 4-6 -o "$work/shot/f.####.exr" \
    || fail "two writers: frames 4-6 failed"
wait $first || fail "two writers: frames 1-3 failed"
for f in 1 2 3 4 5 6; do
    oiiotool --info "$work/shot/f.000$f.exr" >/dev/null 2>&1 || fail "two writers: frame $f missing or unreadable"
done
[ "$(ls -A "$work/shot" | wc -l)" -eq 6 ] || fail "two writers: $(ls -A "$work/shot")"

# --- gkrender's outputs, all or none --------------------------------------
echo old >"$work/keep.exr"
"$gkrender" --res 8x8 --spp 1 -q -o "$work/keep.exr" --deep "$work/keep.exr" >"$work/log" 2>&1 \
    && fail "-o X --deep X accepted"
grep -q "both name" "$work/log" || { fail "-o X --deep X: no clear message"; cat "$work/log"; }
"$gkrender" --res 8x8 --spp 1 -q -o "$work/keep.exr" --preview "$work/p.xyz" >"$work/log" 2>&1 \
    && fail "--preview p.xyz accepted"
grep -q "no image format" "$work/log" || { fail "--preview p.xyz: no clear message"; cat "$work/log"; }
[ "$(cat "$work/keep.exr")" = old ] || fail "a refused run replaced the old output"
"$gkdenoise" "$work/in.exr" -o "$work/out.xyz" >"$work/log" 2>&1 && fail "gkdenoise -o out.xyz accepted"
grep -q "no image format is known" "$work/log" || { fail "-o out.xyz: no reason given"; cat "$work/log"; }
no_temporaries "refused runs"

[ $failures -eq 0 ] && echo "faults: all checks passed"
exit $failures
