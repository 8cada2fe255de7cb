#!/usr/bin/env bash
# The pipeline benchmark against VRIP's figures on this kind of machine (2
# cores): bunny at 0.5 mm and 0.25 mm, dragon at 0.35 mm. For each case it
# runs `holefill reconstruct` twice as separate processes: VRIP's own job
# (space carving, VRIP's hole filler, no operators) and holefill's default
# (operators + minimum-cut filling), and prints merge and extraction time,
# total time, peak memory and the size of the merged volume file (.hfv).
# Usage: scripts/bench_pipeline.sh [--threads N] > docs/benchmarks.md
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/holefill ] || scripts/setup.sh
command -v jq >/dev/null || { echo "bench_pipeline.sh needs jq (scripts/setup.sh installs it)" >&2; exit 1; }
out=out/bench; mkdir -p "$out"
dragon=../shared/data/stanford/dragon_stand/dragonStandRight.conf
# VRIP 0.31 on the same scans on this kind of machine (2 cores), merge with
# space carving + hole-filled extraction, seconds, and its peak memory in MB
# (measured by the issue's author; VRIP is not available here to rerun).
cases=("bunny data/bunny/scans/bun.conf 0.5mm 16.6 424" "bunny data/bunny/scans/bun.conf 0.25mm 62.1 1770")
[ -f "$dragon" ] && cases+=("dragon $dragon 0.35mm 87.8 2360")

cat <<EOT
# Pipeline benchmark

Written by \`scripts/bench_pipeline.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores. "vrip" is VRIP's own job
(space carving, every UNSEEN voxel inside, no operators); "default" is holefill's default (ramp 2 mm,
\`dilate:1,erode:1\`, minimum-cut filling). Total includes reading the scans. VRIP's figures are those
measured for VRIP 0.31 on this kind of machine on the same scans (its volume file: 13.4 MB for the
bunny at 0.5 mm). Each row is its own process.

EOT
printf '| case | job | merge (s) | ops + fill (s) | extract (s) | total (s) | VRIP total (s) | speed-up | peak memory (MB) | VRIP peak (MB) | volume file (MB) | genus |\n'
printf '|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n'
for c in "${cases[@]}"; do
  read -r name conf voxel vrip_s vrip_mb <<<"$c"
  for job in vrip default; do
    args=(--ops none --fill vrip)
    [ "$job" = default ] && args=()
    vol="$out/${name}_${voxel}_${job}.hfv"
    build/holefill merge "$conf" -o "$vol" --voxel "$voxel" "$@" >/dev/null
    build/holefill reconstruct "$conf" -o "$out/${name}_${voxel}_${job}.ply" --voxel "$voxel" "${args[@]}" "$@" \
      --json >"$out/${name}_${voxel}_${job}.json"
    jq -r --arg case "$name $voxel" --arg job "$job" --argjson bytes "$(stat -c %s "$vol")" \
      --argjson vrip_s "$vrip_s" --argjson vrip_mb "$vrip_mb" \
      '"| \($case) | \($job) | \(.seconds.merge|.*100|round/100) | \((.seconds.ops+.seconds.fill)|.*100|round/100) | \(.seconds.extract|.*100|round/100) | \(.seconds.total|.*100|round/100) | \($vrip_s) | \($vrip_s/.seconds.total|.*10|round/10)x | \(.peak_rss_mb|round) | \($vrip_mb) | \($bytes/1e6|.*10|round/10) | \(.topology.genus) |"' \
      "$out/${name}_${voxel}_${job}.json"
  done
done
