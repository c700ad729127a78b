#!/usr/bin/env bash
# Copies a collected sweep folder's report, tables, figures and the run
# pictures its report links to into DEST (what docs/ keeps of a sweep).
# usage: publish.sh SWEEP_DIR DEST
set -euo pipefail
src=$1; dest=$2
mkdir -p "$dest"
for f in report.md runs.csv aggregated.csv fits.json sweep.toml; do
  [ -f "$src/$f" ] && cp "$src/$f" "$dest/"
done
cp "$src"/*.png "$src"/*.svg "$dest/" 2>/dev/null || true
grep -o 'runs/[^)]*\.png' "$src/report.md" | sort -u | while read -r p; do
  mkdir -p "$dest/$(dirname "$p")"
  cp -L "$src/$p" "$dest/$p"
done
