#!/usr/bin/env bash
# Writes the alignment section of docs/results.md (between the markers
# <!-- align --> and <!-- /align -->): for the bunny (0.5 and 0.25 mm) and the
# dragon (0.35 mm), the residuals before and after `holefill align`, and the
# genus of the open surface (--fill none) and of the default reconstruction
# with the poses as given and as refined, each also under 3 random pose
# jitters of 0.02 mm / 0.01 deg (`holefill jitter`), to show how sensitive
# the genus is. The dragon is read from ../shared/data and skipped if
# missing. Usage: scripts/align_results.sh (about 20 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/holefill ] || scripts/setup.sh
out=out/align; mkdir -p "$out"
models=("bunny data/bunny/scans/bun.conf 0.5mm" "bunny data/bunny/scans/bun.conf 0.25mm")
dragon=../shared/data/stanford/dragon_stand/dragonStandRight.conf
[ -f "$dragon" ] && models+=("dragon $dragon 0.35mm")
seeds=(1 2 3)

# "genus/pieces" of a reconstruct --json, and the scan-to-mesh mean and p90.
shape() { jq -r '"\(.topology.genus // "n/a")/\(.topology.components)"' "$1"; }
fidelity() { jq -r '"\(.scan_to_mesh_m.mean * 1000 | . * 1000 | round / 1000) / \(.scan_to_mesh_m.p90 * 1000 | . * 1000 | round / 1000)"' "$1"; }

residual_rows=""; genus_rows=""
declare -A done_align  # a model's scans are aligned once, whatever the voxel
for model in "${models[@]}"; do
  read -r name conf voxel <<<"$model"
  key="${name}_${voxel}"
  if [ -z "${done_align[$name]:-}" ]; then
    done_align[$name]=1
    echo "== $name align" >&2
    build/holefill align "$conf" -o "$out/${name}_aligned.conf" --json >"$out/${name}_align.json"
    for s in "${seeds[@]}"; do
      build/holefill jitter "$conf" -o "$out/${name}_given_j$s.conf" --seed "$s" >/dev/null
      build/holefill jitter "$out/${name}_aligned.conf" -o "$out/${name}_aligned_j$s.conf" --seed "$s" >/dev/null
    done
    a="$out/${name}_align.json"
    residual_rows+="| $name | $(jq '.scans | length' "$a") | $(jq '.edges' "$a") |"
    residual_rows+=" $(jq -r '"\(.before.median_mm * 1000 | round / 1000) / \(.before.p90_mm * 1000 | round / 1000)"' "$a") |"
    residual_rows+=" $(jq -r '"\(.after.median_mm * 1000 | round / 1000) / \(.after.p90_mm * 1000 | round / 1000)"' "$a") |"
    residual_rows+=" $(jq -r '[.scans[].moved_mm] | max * 1000 | round / 1000' "$a") |"
    residual_rows+=" $(jq -r '[.scans[].rotated_deg] | max * 1000 | round / 1000' "$a") |"
    residual_rows+=" $(jq -r '.seconds * 100 | round / 100' "$a") |"$'\n'
  fi
  for poses in given aligned; do
    base="$conf"; [ $poses = aligned ] && base="$out/${name}_aligned.conf"
    open=(); closed=(); fid=""
    for s in 0 "${seeds[@]}"; do
      c="$base"; [ "$s" != 0 ] && c="$out/${name}_${poses}_j$s.conf"
      echo "== $key $poses jitter $s" >&2
      build/holefill reconstruct "$c" -o "$out/tmp.ply" --voxel "$voxel" --fill none --json >"$out/open.json"
      build/holefill reconstruct "$c" -o "$out/tmp.ply" --voxel "$voxel" --evaluate --json >"$out/closed.json"
      open+=("$(jq -r '.topology.genus // "n/a"' "$out/open.json")")
      closed+=("$(shape "$out/closed.json")")
      [ "$s" = 0 ] && fid="$(fidelity "$out/closed.json")"
    done
    genus_rows+="| $name $voxel | $poses | ${open[0]} | ${open[*]:1} | ${closed[0]} | ${closed[*]:1} | $fid |"$'\n'
  done
done
rm -f "$out/tmp.ply" "$out/open.json" "$out/closed.json"

section="<!-- align -->
## Alignment (\`holefill align\`, \`reconstruct --align\`)

Written by \`scripts/align_results.sh\`. Residuals are point-to-plane, over the matches closer than 2 mm
(both ways, every pair of scans), in mm; the largest change of a scan's pose is its samples' centroid
(mm) and its rotation (degrees), the first scan fixed.

| model | scans | pose-graph edges | residual before (median / p90) | after | largest move mm | largest rotation deg | seconds |
|---|--:|--:|--:|--:|--:|--:|--:|
${residual_rows}
Genus of the open surface (\`--fill none\`, pinched vertices split) and genus/pieces of the default
reconstruction, with the poses as given and as refined; the jitter columns are the same after a random
jitter of the poses of 0.02 mm and 0.01 degrees (standard deviations; \`holefill jitter --seed 1..3\`).
Scan-to-mesh distances (mean / p90, mm) are of the unjittered default.

| model | poses | open genus | open, jittered | default genus/pieces | default, jittered | scan to mesh mm |
|---|---|--:|--:|--:|--:|--:|
${genus_rows}<!-- /align -->"

table=docs/results.md
scripts/replace_section.py "$table" align "$section"
echo "wrote the alignment section of $table" >&2
