#!/usr/bin/env bash
# Stops the daemons ci/slurm-up.sh started.
set -uo pipefail
scancel --user=root 2>/dev/null
for pidfile in /run/slurmd.pid /run/slurmctld.pid; do
    [ -s "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null
done
pkill -x slurmd 2>/dev/null
pkill -x slurmctld 2>/dev/null
pkill -x munged 2>/dev/null
# wait until they are gone, so a new cluster can start cleanly
for _ in $(seq 1 50); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || pgrep -x munged >/dev/null || break
    sleep 0.2
done
exit 0
