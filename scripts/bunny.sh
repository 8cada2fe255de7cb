#!/usr/bin/env bash
# The main job: set up (scripts/setup.sh), then reconstruct the bundled
# Stanford bunny scans into a closed mesh (out/bunny.ply, out/bunny.png) and
# print its topology report; then repair the zippered bunny with the
# triangle-fan filler (out/bun_zipper_fan.ply, out/bun_zipper_fan.png).
# Usage: scripts/bunny.sh [extra reconstruct flags, e.g. --voxel 1mm]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
echo "== holefill reconstruct data/bunny/scans/bun.conf"
build/holefill reconstruct data/bunny/scans/bun.conf -o out/bunny.ply --picture out/bunny.png "$@"
echo
echo "== holefill fill-fan data/bunny/reconstruction/bun_zipper.ply"
build/holefill fill-fan data/bunny/reconstruction/bun_zipper.ply -o out/bun_zipper_fan.ply
build/holefill render out/bun_zipper_fan.ply -o out/bun_zipper_fan.png --view 30,-50 \
  --caption "bun_zipper.ply after fill-fan (view from below)"
