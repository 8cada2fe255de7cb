#!/usr/bin/env bash
# Rewrites tests/pipeline/bunny_baseline.json, the stored answer of the
# bunny regression test (tests/pipeline/pipeline_bunny_test.cpp), from
#   holefill reconstruct data/bunny/scans/bun.conf --voxel 2mm --evaluate --json
# with every other option at its default. Run it only when a change of the
# reconstruction is intended, then review the diff and commit the new file
# with the change that caused it.
# Usage: scripts/update_bunny_baseline.sh [path/to/holefill]   (default build/holefill)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/holefill}
[ -x "$bin" ] || { echo "update_bunny_baseline.sh: $bin not found; build it (cmake --build build --target holefill) or pass its path" >&2; exit 1; }
command -v jq >/dev/null || { echo "update_bunny_baseline.sh needs jq (scripts/setup.sh installs it)" >&2; exit 1; }
baseline=tests/pipeline/bunny_baseline.json
tmp=$(mktemp -d)
trap 'rm -rf "$tmp" "$baseline.tmp"' EXIT
"$bin" reconstruct data/bunny/scans/bun.conf --voxel 2mm --evaluate --json -o "$tmp/bunny.ply" >"$tmp/run.json"
# Only the fields the test reads (plus the face count, for the reviewer).
jq --arg cmd "holefill reconstruct data/bunny/scans/bun.conf --voxel 2mm --evaluate --json" '{
    comment: "Written by scripts/update_bunny_baseline.sh; do not edit by hand. Read by tests/pipeline/pipeline_bunny_test.cpp.",
    command: $cmd,
    voxel_m: .voxel_m, recipe: .recipe, fill: .fill,
    topology: (.topology | {closed, manifold, genus, components, boundary_loops, faces}),
    scan_to_mesh_m: (.scan_to_mesh_m | {p90, p99}),
    invented_fraction: .invented.fraction
  }' "$tmp/run.json" >"$baseline.tmp"
mv "$baseline.tmp" "$baseline"
echo "wrote $baseline:"
cat "$baseline"
