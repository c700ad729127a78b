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
exit 0
