#!/usr/bin/env bash
# Writes the alignment section of docs/results.md (between the markers
# <!-- align --> and <!-- /align -->): for the bunny (0.5 and 0.25 mm) and the
# dragon (0.35 mm), the residuals before and after `holefill align`, and the
# genus of the open surface (--fill none) and of the reconstruction, by
# default (aligned) and with --no-align, each also under 3 random jitters of
# the given poses of 0.02 mm / 0.01 deg (`holefill jitter`), with the
# alignment's share of the run and the reasons the handles left were kept. The dragon is read from ../shared/data and skipped if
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
    done
    a="$out/${name}_align.json"
    residual_rows+="| $name | $(jq '.scans | length' "$a") | $(jq '.edges' "$a") |"
    residual_rows+=" $(jq -r '"\(.before.median_mm * 1000 | round / 1000) / \(.before.p90_mm * 1000 | round / 1000)"' "$a") |"
    residual_rows+=" $(jq -r '"\(.after.median_mm * 1000 | round / 1000) / \(.after.p90_mm * 1000 | round / 1000)"' "$a") |"
    residual_rows+=" $(jq -r '[.scans[].moved_mm] | max * 1000 | round / 1000' "$a") |"
    residual_rows+=" $(jq -r '[.scans[].rotated_deg] | max * 1000 | round / 1000' "$a") |"
    residual_rows+=" $(jq -r '.seconds * 100 | round / 100' "$a") |"$'\n'
  fi
  # The default aligns; --no-align merges the poses as given. Each also on
  # three jitters of the given poses, which the default must not notice.
  for mode in no-align default; do
    flags=(); [ $mode = no-align ] && flags=(--no-align)
    open=(); closed=(); fid=""; share=""
    for s in 0 "${seeds[@]}"; do
      c="$conf"; [ "$s" != 0 ] && c="$out/${name}_given_j$s.conf"
      echo "== $key $mode jitter $s" >&2
      build/holefill reconstruct "$c" -o "$out/tmp.ply" --voxel "$voxel" "${flags[@]}" --fill none --json >"$out/open.json"
      build/holefill reconstruct "$c" -o "$out/tmp.ply" --voxel "$voxel" "${flags[@]}" --evaluate --explain-handles \
        --json >"$out/closed.json"
      open+=("$(jq -r '.topology.genus // "n/a"' "$out/open.json")")
      closed+=("$(shape "$out/closed.json")")
      if [ "$s" = 0 ]; then
        fid="$(fidelity "$out/closed.json")"
        share="$(jq -r '"\(.seconds.align * 100 | round / 100) s of \(.seconds.total * 10 | round / 10) s (\(.seconds.align / .seconds.total * 1000 | round / 10) %)"' "$out/closed.json")"
        kept="$(jq -r '[.handles.kept[]?.reason] + (if .handles.kept_unlocated > 0 then ["\(.handles.kept_unlocated) unlocated"] else [] end) | join(", ")' "$out/closed.json")"
      fi
    done
    [ $mode = no-align ] && share="–"
    genus_rows+="| $name $voxel | $mode | ${open[0]} | ${open[*]:1} | ${closed[0]} | ${closed[*]:1} | $fid | $share | ${kept:-–} |"$'\n'
  done
done
rm -f "$out/tmp.ply" "$out/open.json" "$out/closed.json"

section="<!-- align -->
## Alignment (\`holefill align\`, on by default in \`reconstruct\`)

Written by \`scripts/align_results.sh\`. Residuals are point-to-plane, over the matches closer than 2 mm
(both ways, every pair of scans), in mm; the largest change of a scan's pose is its samples' centroid
(mm) and its rotation (degrees), the first scan fixed.

| model | scans | pose-graph edges | residual before (median / p90) | after | largest move mm | largest rotation deg | seconds |
|---|--:|--:|--:|--:|--:|--:|--:|
${residual_rows}
Genus of the open surface (\`--fill none\`, pinched vertices split) and genus/pieces of the
reconstruction, by default (the poses aligned first) and with \`--no-align\` (the poses as given); the
jitter columns are the same on the given poses after a random jitter of 0.02 mm and 0.01 degrees
(standard deviations; \`holefill jitter --seed 1..3\`). Scan-to-mesh distances (mean / p90, mm), the
alignment's share of the run and why the handles left were kept (\`--explain-handles\`, whose search
is part of the run's time) are of the unjittered run.

| model | poses | open genus | open, jittered | genus/pieces | jittered | scan to mesh mm | alignment | handles kept |
|---|---|--:|--:|--:|--:|--:|--:|---|
${genus_rows}<!-- /align -->"

table=docs/results.md
scripts/replace_section.py "$table" align "$section"
echo "wrote the alignment section of $table" >&2
