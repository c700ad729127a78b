#!/usr/bin/env bash
# Open question 3: the channel at qN = 8 to 18 started from a rolling state
# (the end of a qN = 24 run of 40 cycles), 300 measured cycles each.
# usage: channel-rolling.sh GRANCONV OUT
set -euo pipefail
bin=$1; out=$2
mkdir -p "$out"
[ -f "$out/rolling-qn24/summary.json" ] || "$bin" run -q --no-plots --force --out "$out/rolling-qn24" \
  --set walls.sides=periodic --set collisions.qn=24 --set run.warmup_cycles=0 --set run.cycles=40
for q in 8 10 12 14 16 18; do
  [ -f "$out/qn$q/summary.json" ] && continue
  "$bin" run -q --no-plots --force --from "$out/rolling-qn24" --out "$out/qn$q" \
    --set collisions.qn=$q --set run.warmup_cycles=20 --set run.cycles=300
done
