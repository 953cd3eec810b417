#!/usr/bin/env bash
# Whether two builds render the same images: usage scripts/same_images.sh OLD NEW
# Every gallery and stress scene: beam at 256^2 (1 beam per pixel), at 128^2
# (4 beams per pixel, and --form mean-value), ray at 128^2, sample at 96^2.
# PNGs are compared byte for byte, EXRs with `beamcast compare` (any missed
# or false pixel, coverage, depth or normal error counts as a difference).
set -uo pipefail
OLD=$1; NEW=$2
cd "$(dirname "$0")/.."
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
variants=("beam:--width 256 --height 256" "b4:--width 128 --height 128 --bpp 4"
          "mv:--width 128 --height 128 --form mean-value" "ray:--width 128 --height 128 --method ray"
          "smp:--width 96 --height 96 --method sample")
n=0; bad=0
for s in scenes/*.toml scenes/stress/*.toml; do
  name=$(basename "$s" .toml)
  for v in "${variants[@]}"; do
    tag=${v%%:*}; flags=${v#*:}; n=$((n + 1))
    for b in old new; do
      bin=$OLD; [ "$b" = new ] && bin=$NEW
      # shellcheck disable=SC2086
      "$bin" render "$s" -o "$tmp/$b.png" --exr "$tmp/$b.exr" $flags >/dev/null 2>&1 || echo "render failed: $b $name $tag"
    done
    same=1
    cmp -s "$tmp/old.png" "$tmp/new.png" || same=0
    "$NEW" compare "$tmp/new.exr" "$tmp/old.exr" --json "$tmp/m.json" >/dev/null 2>&1 || same=0
    python3 -c "import json,sys; d=json.load(open('$tmp/m.json')); sys.exit(any(d[k] for k in ['missed','false_hits','fattened','coverage_error','depth_error_p99','normal_error_p99_deg','nan_pixels']))" || same=0
    [ $same = 1 ] || { echo "differs: $name $tag"; bad=$((bad + 1)); }
  done
done
echo "$n compared, $bad differ"
