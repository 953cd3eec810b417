#!/usr/bin/env bash
# Device time of two builds side by side: usage scripts/ab_device_time.sh OLD NEW [ROUNDS]
# Renders the benchmark's five scenes at 512^2 with OLD and NEW alternating,
# ROUNDS times each, and prints per scene the median device ms and new/old.
set -euo pipefail
OLD=$1; NEW=$2; R=${3:-3}
cd "$(dirname "$0")/.."
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for s in torus kummer barth tangle blobs; do
  for _ in $(seq "$R"); do
    for b in old new; do
      bin=$OLD; [ "$b" = new ] && bin=$NEW
      "$bin" render "scenes/$s.toml" -o "$tmp/x.png" --stats "$tmp/$b.json" --width 512 --height 512 >/dev/null
      python3 -c "import json,sys; d=json.load(open('$tmp/$b.json')); print('$s', '$b', d['device_ms'], d['interval_evals'])"
    done
  done
done > "$tmp/runs.txt"
python3 - "$tmp/runs.txt" <<'PY'
import collections, statistics, sys
d = collections.defaultdict(list); ev = collections.defaultdict(set)
for line in open(sys.argv[1]):
    s, b, ms, e = line.split(); d[(s, b)].append(float(ms)); ev[(s, b)].add(e)
for s in dict.fromkeys(k[0] for k in d):
    o, n = statistics.median(d[(s, 'old')]), statistics.median(d[(s, 'new')])
    print(f"{s:8s} old {o:7.1f} ms  new {n:7.1f} ms  new/old {n / o:5.2f}  same evaluations: {ev[(s, 'old')] == ev[(s, 'new')]}")
PY
