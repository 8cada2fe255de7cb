#!/usr/bin/env bash
# The pipeline benchmark against VRIP's figures on this kind of machine (2
# cores): bunny at 0.5 mm and 0.25 mm, dragon at 0.35 mm. For each case it
# runs `holefill reconstruct` twice as separate processes: VRIP's own job
# (space carving, VRIP's hole filler, no operators) and holefill's default
# (operators + minimum-cut filling), and prints merge and extraction time,
# total time, peak memory and the size of the merged volume file (.hfv).
# Usage: scripts/bench_pipeline.sh [--threads N]
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/holefill ] || scripts/setup.sh
command -v jq >/dev/null || { echo "bench_pipeline.sh needs jq (scripts/setup.sh installs it)" >&2; exit 1; }
out=out/bench; mkdir -p "$out"
dragon=../shared/data/stanford/dragon_stand/dragonStandRight.conf
cases=("bunny data/bunny/scans/bun.conf 0.5mm" "bunny data/bunny/scans/bun.conf 0.25mm")
[ -f "$dragon" ] && cases+=("dragon $dragon 0.35mm")

printf '| case | job | merge (s) | ops + fill (s) | extract (s) | total (s) | peak memory (MB) | volume file (MB) | genus |\n'
printf '|---|---|--:|--:|--:|--:|--:|--:|--:|\n'
for c in "${cases[@]}"; do
  read -r name conf voxel <<<"$c"
  for job in vrip default; do
    args=(--ops none --fill vrip)
    [ "$job" = default ] && args=()
    vol="$out/${name}_${voxel}_${job}.hfv"
    build/holefill merge "$conf" -o "$vol" --voxel "$voxel" "$@" >/dev/null
    build/holefill reconstruct "$conf" -o "$out/${name}_${voxel}_${job}.ply" --voxel "$voxel" "${args[@]}" "$@" \
      --json >"$out/${name}_${voxel}_${job}.json"
    jq -r --arg case "$name $voxel" --arg job "$job" --argjson mb "$(stat -c %s "$vol")" \
      '"| \($case) | \($job) | \(.seconds.merge|.*100|round/100) | \((.seconds.ops+.seconds.fill)|.*100|round/100) | \(.seconds.extract|.*100|round/100) | \(.seconds.total|.*100|round/100) | \(.peak_rss_mb|round) | \($mb/1e6|.*10|round/10) | \(.topology.genus) |"' \
      "$out/${name}_${voxel}_${job}.json"
  done
done
