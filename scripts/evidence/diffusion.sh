#!/usr/bin/env bash
# The diffusion tables of docs/evidence/diffusion.md: the capped sphere of
# scripts/caps_results.sh (radius 35 mm, no data within 40 degrees of +y,
# 16 views at 0.5 mm, reconstructed at 1 mm), closed by `diffuse:N` or
# `diffuse-normal:N` (after the default recipe) and then the cut with flat
# caps or the default caps, for N = 4, 8, 16 (and 32 plain); the cap error is
# `holefill compare --cone 0,1,0,40` against the true sphere, mean / max in
# mm. It reuses the sphere and its scans from out/caps where
# scripts/caps_results.sh left them, else makes them the same way (about 20
# runs of a second each on one core).
# Usage: scripts/evidence/diffusion.sh [DIR]  (default out/caps). Needs jq;
# HOLEFILL=path/to/holefill picks another build, THREADS=N the threads.
set -euo pipefail
h=${HOLEFILL:-build/holefill}
threads=${THREADS:-0}
dir=${1:-out/caps}
if [ ! -f "$dir/sphere.ply" ] || [ ! -f "$dir/sphere_0_1_0_40/scans.conf" ]; then
  mkdir -p "$dir"
  "$h" synth sphere -o "$dir/sphere.hfv" --voxel 0.0007 --scale 0.035 >/dev/null
  "$h" extract "$dir/sphere.hfv" -o "$dir/sphere.ply" >/dev/null
  "$h" scan-sim "$dir/sphere.ply" -o "$dir/sphere_0_1_0_40" --views 16 --spacing 0.5mm --no-data-cap 0,1,0,40 \
    >/dev/null
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# "mean / max" in mm of the cap of a reconstruction with these flags.
cap_error() {
  "$h" reconstruct "$dir/sphere_0_1_0_40/scans.conf" -o "$tmp/m.ply" --voxel 1mm --threads "$threads" "$@" \
    --quiet >/dev/null
  "$h" compare "$tmp/m.ply" "$dir/sphere.ply" --cone 0,1,0,40 --json |
    jq -r '"\(.mean_m * 100000 | round / 100) / \(.max_m * 100000 | round / 100)"'
}
echo "| reach | \`diffuse:N\`, then flat caps | \`diffuse-normal:N\`, then flat caps | \`diffuse:N\`, then smooth caps | \`diffuse-normal:N\`, then smooth caps |"
echo "|---|---|---|---|---|"
for n in 4 8 16; do
  row="| $n |"
  for caps in flat smooth; do
    for op in diffuse diffuse-normal; do
      row+=" $(cap_error --ops "dilate:1,erode:1,$op:$n" --caps "$caps") |"
    done
  done
  echo "$row"
done
echo
echo "\`diffuse:32\`, then flat caps: $(cap_error --ops dilate:1,erode:1,diffuse:32 --caps flat)"
echo "no diffusion, flat caps (the cut's lid): $(cap_error --caps flat)"
echo "no diffusion, the default caps: $(cap_error)"
