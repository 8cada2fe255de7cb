#!/usr/bin/env bash
# Writes docs/results.md, the results table (the thesis's Table 4.1 on our
# data): bunny (0.5 mm) and dragon (0.35 mm) x operators (none / the default
# recipe) x filler (vrip / fan / cut), each run as its own process so that
# its time and peak memory are its own. Every figure comes from
# `holefill reconstruct --json --evaluate`; pictures go to docs/results/.
# The dragon scans are read from ../shared/data (not bundled); its rows are
# skipped if they are missing. Usage: scripts/results.sh [--quick]
# (--quick: bunny only, at 1 mm, written to out/results/ instead of docs/,
# for a fast check of the script).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/holefill ] || scripts/setup.sh
quick=0; [ "${1:-}" = "--quick" ] && quick=1

out=out/results; pics=docs/results; table=docs/results.md
[ $quick = 1 ] && { pics=out/results/pictures; table=out/results/results.md; }
mkdir -p "$out" "$pics"
models=("bunny data/bunny/scans/bun.conf 0.5mm")
dragon=../shared/data/stanford/dragon_stand/dragonStandRight.conf
if [ $quick = 1 ]; then
  models=("bunny data/bunny/scans/bun.conf 1mm")
elif [ -f "$dragon" ]; then
  models+=("dragon $dragon 0.35mm")
fi

jsons=()
for model in "${models[@]}"; do
  read -r name conf voxel <<<"$model"
  for ops in none default; do
    recipe=()
    [ "$ops" = none ] && recipe=(--ops none)
    # cut-keep: the minimum cut without the handle stage (the default before it).
    for fill in vrip fan cut-keep cut; do
      row="${name}_ops-${ops}_fill-${fill}"
      extra=()
      [ "$fill" = cut-keep ] && extra=(--no-handle-removal)
      [ "$fill" = cut ] && [ "$ops" = default ] && extra=(--keep-volume "$out/$row.hfv")
      echo "== $row" >&2
      build/holefill reconstruct "$conf" -o "$out/$row.ply" --voxel "$voxel" --fill "${fill%-keep}" "${recipe[@]}" \
        "${extra[@]}" --picture "$pics/$row.png" --picture-size 480x480 --evaluate --json >"$out/$row.json"
      jsons+=("$out/$row.json")
    done
  done
done
# Where the handles the default leaves are (every one, however large).
for model in "${models[@]}"; do
  read -r name conf voxel <<<"$model"
  row="${name}_ops-default_fill-cut"
  echo "== $name handles" >&2
  build/holefill handles "$out/$row.hfv" --filled --radius 32 --picture "$pics/${name}_handles.png" \
    >"$out/${name}_handles.txt"
  rm -f "$out/$row.hfv"
done
# The alignment and caps sections (scripts/align_results.sh, about 20
# minutes; scripts/caps_results.sh, about 5) are kept as they were; those
# scripts rewrite them.
kept_sections=()
for marker in align caps; do
  if [ -f "$table" ] && grep -q "<!-- $marker -->" "$table"; then
    kept_sections+=("$(sed -n "/<!-- $marker -->/,/<!-- \/$marker -->/p" "$table")")
  fi
done
build/holefill results-table "${jsons[@]}" -o "$table" --title "Results on real scans" \
  --preamble docs/results-preamble.md
for section in "${kept_sections[@]}"; do printf '\n%s\n' "$section" >>"$table"; done
