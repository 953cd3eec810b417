#!/usr/bin/env bash
# usage: scripts/one_shot.sh [BINARY] [ROUNDS]
# What a one-shot use of beamcast costs (wall time and peak resident memory
# per process, warm caches): `devices`, one render of the orthographic
# Kummer at 512² (bench/scenes/kummer_ortho.toml), and the gallery
# (scenes/*.toml) at 256² as one batch. Each is run once to warm the
# caches, then ROUNDS times; prints every round, so compare binaries side
# by side in one run, never against figures from another machine or load.
set -euo pipefail
BIN=${1:-build/beamcast}
ROUNDS=${2:-3}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
measure() {  # NAME COMMAND...
  local name=$1; shift
  "$@" >/dev/null 2>&1 || { echo "$name: failed: $*" >&2; exit 1; }
  for ((i = 1; i <= ROUNDS; i++)); do
    /usr/bin/time -f "$name	%e s	%M KB" "$@" 2>&1 >/dev/null | tail -1
  done
}
measure devices "$BIN" devices
measure one-shot "$BIN" render bench/scenes/kummer_ortho.toml -o "$OUT/kummer.png"
measure batch "$BIN" render scenes --width 256 --height 256 --out-dir "$OUT/gallery"
