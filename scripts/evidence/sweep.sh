#!/usr/bin/env bash
# Runs `holefill reconstruct CONF --voxel VOXEL FLAGS --json` once per flag
# set, each as its own process, and prints one Markdown row per run: the
# flags, the genus and pieces entering the handle stage (where it ran), the
# output's genus, its largest piece's genus, its pieces, and the pipeline's
# seconds. The by-hand measurements of docs/evidence/ name their runs in
# this form. Usage, from the repository root:
#   scripts/evidence/sweep.sh CONF VOXEL "FLAGS" ["FLAGS" ...]
# one quoted flag set per argument ("" for the defaults). Needs jq;
# HOLEFILL=path/to/holefill picks another build (default build/holefill).
set -euo pipefail
h=${HOLEFILL:-build/holefill}
if [ $# -lt 3 ]; then
  sed -n '2,10p' "$0" >&2
  exit 1
fi
conf=$1 voxel=$2
shift 2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| flags | entering the handle stage: genus, pieces | genus | largest piece's genus | pieces | seconds |"
echo "|---|--:|--:|--:|--:|--:|"
for flags in "$@"; do
  # shellcheck disable=SC2086  # a flag set is split into its flags
  "$h" reconstruct "$conf" -o "$tmp/mesh.ply" --voxel "$voxel" $flags --json --quiet >"$tmp/run.json"
  jq -r --arg flags "${flags:-(defaults)}" '
    "| `\($flags)` | \(if .handles then "\(.handles.before.genus), \(.handles.before.components)" else "–" end)"
    + " | \(.topology.genus // "n/a") | \(.topology.largest_component_genus // "n/a")"
    + " | \(.topology.components) | \(.seconds.total * 100 | round / 100) |"' "$tmp/run.json"
done
