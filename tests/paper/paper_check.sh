#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# Small version of scripts/reproduce-paper (see docs/results.md), for ctest.
#
#   paper_check.sh render GKRENDER GKDENOISE WORKDIR
#       renders Cloud and Smoke at 64x64 with gkrender (a 256 spp reference and
#       a 16 spp test image with an independent seed), runs the four filters
#       with the paper's section 3 parameters (13x13) through gkdenoise and
#       writes eq. 3 (gkdenoise --rmslab) to WORKDIR/rms.txt: "scene method rms".
#   paper_check.sh lower WORKDIR
#       asserts that each filter lowers the RMS of the path-traced input.
#   paper_check.sh beats WORKDIR SCENE [known_failure]
#       asserts that gradient (the paper's filter) beats bilateral on SCENE
#       (with known_failure: that it does not, and that the rows are there).
#   paper_check.sh best WORKDIR SCENE
#       asserts that volume (our denoiser) beats every other filter on SCENE.
#
# Needs only bash, awk and the two binaries (no Python, no network).
# Sizes can be changed with PAPER_CHECK_RES, _SPP, _REF_SPP, _THREADS.
set -euo pipefail
mode=$1; shift
filters="bilateral extbilateral trilateral gradient volume"

case $mode in
render)
  gkrender=$1; gkdenoise=$2; work=$3
  res=${PAPER_CHECK_RES:-64x64}
  spp=${PAPER_CHECK_SPP:-16}
  ref_spp=${PAPER_CHECK_REF_SPP:-256}
  threads=${PAPER_CHECK_THREADS:-2}
  mkdir -p "$work"
  # The paper's section 3 parameters, 13x13 window (radius 6).
  declare -A params=(
    [bilateral]="sigma_d=2:sigma_l=20"
    [extbilateral]="sigma_d=3:sigma_l=10"
    [trilateral]="sigma_s=2:sigma_s2=2.236:sigma_i=40:sigma_j=50"
    [gradient]="sigma_d=2:sigma_l=10:sigma_g=3"
  )
  modifiers() {  # the paper's filters at 13x13; volume takes no parameters
    if [[ $1 == volume ]]; then echo "filter=volume"; else echo "filter=$1:radius=6:${params[$1]}"; fi
  }
  rms() {  # rms A B -> the number gkdenoise prints
    local v
    v=$("$gkdenoise" -q "$1" "$2" --rmslab | awk -F': ' '/RMS Lab error/ {print $NF}')
    [[ -n $v ]] || { echo "no RMS from gkdenoise --rmslab $1 $2" >&2; exit 2; }
    echo "$v"
  }
  table=$work/rms.txt.tmp
  : > "$table"
  for scene in cloud smoke; do
    ref=$work/${scene}_ref.exr; pt=$work/${scene}_pt.exr
    "$gkrender" -q --scene "$scene" --res "$res" --spp "$ref_spp" --seed 7919 --threads "$threads" -o "$ref"
    "$gkrender" -q --scene "$scene" --res "$res" --spp "$spp" --seed $((1000 + spp)) --threads "$threads" -o "$pt"
    echo "$scene PT $(rms "$pt" "$ref")" >> "$table"
    for f in $filters; do
      out=$work/${scene}_$f.exr
      "$gkdenoise" -q --threads "$threads" "$pt" --denoise:$(modifiers "$f") -o "$out"
      echo "$scene $f $(rms "$out" "$ref")" >> "$table"
    done
  done
  mv "$table" "$work/rms.txt"
  echo "RMS (eq. 3) at $res, PT $spp spp vs a $ref_spp spp reference:"
  cat "$work/rms.txt"
  ;;
lower)
  work=$1
  awk -v filters="$filters" '
    { v[$1 " " $2] = $3; s[$1] = 1 }
    END {
      n = split(filters, f, " "); bad = 0
      for (sc in s) for (i = 1; i <= n; i++) {
        k = sc " " f[i]
        if (!(k in v) || !((sc " PT") in v)) { print "missing " k; bad = 1; continue }
        ok = v[k] + 0 < v[sc " PT"] + 0
        printf "%s: %s %s: %s -> %s\n", (ok ? "ok" : "FAIL"), sc, f[i], v[sc " PT"], v[k]
        if (!ok) bad = 1
      }
      exit bad
    }' "$work/rms.txt"
  ;;
beats)
  # A third argument `known_failure` expects the claim not to hold: the
  # check then passes only on the rows being there and the claim failing,
  # and fails on missing rows or on the day the claim starts to hold.
  work=$1; scene=$2; expect=${3:-holds}
  awk -v sc="$scene" -v expect="$expect" '
    $1 == sc && $2 == "gradient" { g = $3 } $1 == sc && $2 == "bilateral" { b = $3 }
    END {
      if (g == "" || b == "") { print "missing rows for " sc; exit 2 }
      holds = g + 0 < b + 0
      printf "%s: %s gradient %s %s bilateral %s\n", (holds ? "holds" : "does not hold"), sc, g, (holds ? "<" : ">="), b
      if (expect == "known_failure") {
        if (holds) print "FAIL: the known failure now holds: make the test strict (tests/paper/CMakeLists.txt)"
        else print "ok: the known failure, as recorded in docs/results.md"
        exit holds
      }
      exit !holds
    }' "$work/rms.txt"
  ;;
best)
  work=$1; scene=$2
  awk -v sc="$scene" -v filters="$filters" '
    $1 == sc { v[$2] = $3 }
    END {
      if (!("volume" in v)) { print "missing volume row for " sc; exit 2 }
      n = split(filters, f, " "); bad = 0
      for (i = 1; i <= n; i++) {
        if (f[i] == "volume") continue
        if (!(f[i] in v)) { print "missing " f[i] " row for " sc; bad = 1; continue }
        ok = v["volume"] + 0 < v[f[i]] + 0
        printf "%s: %s volume %s %s %s %s\n", (ok ? "ok" : "FAIL"), sc, v["volume"], (ok ? "<" : ">="), f[i], v[f[i]]
        if (!ok) bad = 1
      }
      exit bad
    }' "$work/rms.txt"
  ;;
*) echo "usage: $0 render|lower|beats|best ..." >&2; exit 2 ;;
esac
