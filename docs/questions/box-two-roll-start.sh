#!/usr/bin/env bash
# Open question 1 (hysteresis): the box started from a two-roll state (the
# end of box-large-qn's run 0005-qn34-seed6, two rolls in every window) at
# qN = 20 to 50, 100 measured cycles each after 10 of warm-up.
# usage: box-two-roll-start.sh GRANCONV FROM_RUN OUT
set -euo pipefail
bin=$1; from=$2; out=$3
mkdir -p "$out"
for q in 20 26 30 34 38 44 50; do
  [ -f "$out/qn$q/summary.json" ] && continue
  "$bin" run -q --no-plots --force --from "$from" --out "$out/qn$q" \
    --set collisions.qn=$q --set run.warmup_cycles=10 --set run.cycles=100
done
