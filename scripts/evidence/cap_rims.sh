#!/usr/bin/env bash
# Prints the rim figures that choose each cap's shape (docs/evidence/caps.md,
# "Which shape"): for the largest cap of each synthetic shape of
# scripts/caps_results.sh, its rim's RMS distance to its plane (voxels), the
# rim angle, the turn, and the shape taken with the reason `reconstruct
# --json` gives; then, for the bunny and the dragon, how many caps took each
# shape. It reads the default runs that scripts/caps_results.sh leaves in
# out/caps (run that first; this reads files only, in a second).
# Usage: scripts/evidence/cap_rims.sh [DIR]  (default out/caps). Needs jq.
set -euo pipefail
dir=${1:-out/caps}
cases=("sphere_0_1_0_20 sphere, 20° cap missing" "sphere_0_1_0_40 sphere, 40° cap missing"
  "sphere_0_1_0_60 sphere, 60° cap missing" "torus_0_0__1_80 torus seen from above (underside)"
  "cylinder_0__1_0_30 cylinder on a table" "box_0__1_0_30 box on a table" "statue_0__1_0_25 statue on a table")
echo "| case | rim RMS (voxels) | rim angle | turn | shape taken |"
echo "|---|--:|--:|--:|---|"
for c in "${cases[@]}"; do
  read -r key name <<<"$c"
  jq -r --arg name "$name" '.voxel_m as $v | .caps.list[0] |
    "| \($name) | \(.rim_rms_m / $v * 100 | round / 100) | \(.rim_angle_deg | round)° | \(.turn * 100 | round / 100)"
    + " | \(.shape) (\(.reason)) |"' "$dir/${key}_smooth.json"
done
echo
for model in bunny dragon; do
  j="$dir/${model}_smooth.json"
  [ -f "$j" ] || continue
  jq -r --arg model "$model" '.caps as $c | [$c.list[] | select(.shape == "planar") | .vertices] as $planar |
    "\($model): \($c.planar_caps) of \($c.caps) caps planar (at most \($planar | max // 0) vertices each),"
    + " \($c.curved_caps) curved, \($c.kept_caps) keep the lid"' "$j"
done
