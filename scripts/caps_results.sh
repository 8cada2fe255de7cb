#!/usr/bin/env bash
# Writes the caps section of docs/results.md (between the markers
# <!-- caps --> and <!-- /caps -->): the error of the caps against a known
# true surface (a sphere of radius 35 mm whose top returned no data, for
# three cap sizes, and a torus seen only from above), and the bunny (0.5 mm)
# and the dragon (0.35 mm) reconstructed with VRIP's rule, the cut's flat
# caps and the default smooth caps, with pictures. The dragon is read from
# ../shared/data and skipped if missing. Usage: scripts/caps_results.sh
# [PREVIOUS_HOLEFILL] (about 5 minutes on 2 cores): a previous build's
# binary, if given, also reconstructs the turntable solids, the bunny and the
# dragon with its defaults, for the "before" pictures and rows.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/holefill ] || scripts/setup.sh
h=build/holefill
before=${1:-}
[ -z "$before" ] || [ -x "$before" ] || { echo "caps_results: $before is not an executable" >&2; exit 1; }
out=out/caps; pics=docs/results; mkdir -p "$out" "$pics"

# "mean / max" in mm of a `compare --json`.
mean_max() { jq -r '"\(.mean_m * 100000 | round / 100) / \(.max_m * 100000 | round / 100)"' "$1"; }
# The ways a hole may be closed, as reconstruct flags.
declare -A way=([vrip]="--fill vrip --ops none" [flat]="--caps flat" [diffuse]="--ops dilate:1,erode:1,diffuse:8 --caps flat"
  [smooth1]="--caps curved --cap-continuity 1" [curved]="--caps curved" [smooth]="")
ways=(vrip flat diffuse smooth1 curved smooth)
declare -A way_name=([vrip]="VRIP's rule" [flat]="cut, flat caps" [diffuse]="diffuse:8, then the cut (flat caps)"
  [smooth1]="cut, every cap curved, continuity 1" [curved]="cut, every cap curved (continuity 2)"
  [smooth]="cut, each cap planar or curved by its rim (default)" [before]="the previous build's default")

echo "== shapes" >&2
$h synth sphere -o "$out/sphere.hfv" --voxel 0.0007 --scale 0.035 >/dev/null
$h extract "$out/sphere.hfv" -o "$out/sphere.ply" >/dev/null
$h synth torus -o "$out/torus.hfv" --voxel 0.0007 --scale 0.03 >/dev/null
$h extract "$out/torus.hfv" -o "$out/torus.ply" >/dev/null
for shape in cylinder box statue; do
  $h synth "$shape" -o "$out/$shape.hfv" --voxel 0.0005 --scale 0.05 >/dev/null
  $h extract "$out/$shape.hfv" -o "$out/$shape.ply" >/dev/null
done
shape_rows=""
# "SHAPE CONE": no data in the cone; "SHAPE CONE table": standing on a
# turntable (no data under it, no carving below it), the cone its bottom.
for case in "sphere 0,1,0,20" "sphere 0,1,0,40" "sphere 0,1,0,60" "torus 0,0,-1,80" \
  "cylinder 0,-1,0,30 table" "box 0,-1,0,30 table" "statue 0,-1,0,25 table"; do
  read -r shape cone table <<<"$case"
  key="${shape}_${cone//[,-]/_}"
  if [ -n "$table" ]; then
    $h scan-sim "$out/$shape.ply" -o "$out/$key" --views 10 --spacing 0.5mm --layout turntable --elevation 20 \
      --turntable 0 >/dev/null
    row="| $shape on a turntable, its bottom (within ${cone##*,}° of (${cone%,*})) |"
  else
    $h scan-sim "$out/$shape.ply" -o "$out/$key" --views 16 --spacing 0.5mm --no-data-cap "$cone" >/dev/null
    row="| $shape, no data within ${cone##*,}° of (${cone%,*}) |"
  fi
  for w in "${ways[@]}"; do
    # shellcheck disable=SC2086
    $h reconstruct "$out/$key/scans.conf" -o "$out/${key}_$w.ply" --voxel 1mm ${way[$w]} --json >"$out/${key}_$w.json"
    $h compare "$out/${key}_$w.ply" "$out/$shape.ply" --cone "$cone" --json >"$out/${key}_$w.cmp.json"
    row+=" $(mean_max "$out/${key}_$w.cmp.json") |"
  done
  row+=" $(jq -r '.topology.genus' "$out/${key}_smooth.json")/$(jq -r '.topology.components' "$out/${key}_smooth.json") |"
  shape_rows+="$row"$'\n'
done
for w in flat smooth; do
  $h render "$out/sphere_0_1_0_40_$w.ply" -o "$pics/caps_sphere_$w.png" --view 0,10 --size 360x360 \
    --caption "sphere, 40 deg cap: ${way_name[$w]}" >/dev/null
done
# "Before": the previous build's default where given, else every cap curved.
was=curved; was_name="every cap curved"
before_rows=""
if [ -n "$before" ]; then
  was=before; was_name="the previous build"
  for shape in cylinder box statue; do
    cone=0,-1,0,30; [ "$shape" = statue ] && cone=0,-1,0,25
    key="${shape}_${cone//[,-]/_}"
    "$before" reconstruct "$out/$key/scans.conf" -o "${out}/${key}_before.ply" --voxel 1mm >/dev/null
    $h compare "$out/${key}_before.ply" "$out/$shape.ply" --cone "$cone" --json >"$out/${key}_before.cmp.json"
    before_rows+="$shape $(mean_max "$out/${key}_before.cmp.json"), "
  done
fi
for w in "$was" smooth; do
  $h render "$out/cylinder_0__1_0_30_$w.ply" -o "$pics/caps_cylinder_$w.png" --view 20,-30 --size 360x360 \
    --caption "cylinder on a table, from below: ${w/smooth/default}" >/dev/null
done

models=("bunny data/bunny/scans/bun.conf 0.5mm 30,-60")
dragon=../shared/data/stanford/dragon_stand/dragonStandRight.conf
[ -f "$dragon" ] && models+=("dragon $dragon 0.35mm 60,-50")
model_rows=""
declare -A beyond=()
for model in "${models[@]}"; do
  read -r name conf voxel view <<<"$model"
  model_ways=(vrip flat curved smooth)
  # Diffusing a whole statue holds its volume dense (ops.h): the bunny only.
  [ "$name" = bunny ] && model_ways=(vrip flat diffuse curved smooth)
  [ -n "$before" ] && model_ways+=(before)
  for w in "${model_ways[@]}"; do
    echo "== $name $w" >&2
    j="$out/${name}_$w.json"
    run=$h; [ "$w" = before ] && run=$before
    # shellcheck disable=SC2086
    $run reconstruct "$conf" -o "$out/${name}_$w.ply" --voxel "$voxel" ${way[$w]:-} --evaluate --json >"$j"
    model_rows+="| $name $voxel | ${way_name[$w]} |"
    model_rows+=" $(jq -r '"\(.topology.genus // "n/a") | \(.topology.components) | \(.topology.closed)"' "$j") |"
    model_rows+=" $(jq -r '"\(.scan_to_mesh_m.p90 * 1000000 | round / 1000) | \(.invented.invented_m2 * 1000000 | round) mm² (\(.invented.fraction * 1000 | round / 10) %) | \(.seconds.total * 10 | round / 10) | \(.seconds.caps * 100 | round / 100) | \(.peak_rss_mb | round)"' "$j") |"$'\n'
    # The caps' vertices (those the flat run has elsewhere) beyond the box of
    # the observed vertices grown by 2 mm.
    case $w in curved | smooth | before)
      beyond[$name.$w]=$(scripts/caps_beyond_box.py "$out/${name}_flat.ply" "$out/${name}_$w.ply" 0.002) ;;
    esac
    [ "$w" = flat ] || [ "$w" = "$was" ] || [ "$w" = smooth ] || continue
    $h render "$out/${name}_$w.ply" -o "$pics/caps_${name}_$w.png" --view "$view" --size 360x360 \
      --caption "$name from below: $w" >/dev/null
  done
done

before_note=""
[ -z "$before" ] || before_note="; the previous build: bunny ${beyond[bunny.before]:-n/a}, dragon \
${beyond[dragon.before]:-n/a}, and its bottoms on a turntable (mean / max mm) ${before_rows%, }"
section="<!-- caps -->
## Shaping the caps (\`reconstruct --caps\`)

Written by \`scripts/caps_results.sh\`. The shapes: a sphere of radius 35 mm (marching cubes at 0.7 mm,
\`synth\` + \`extract\`) and a torus (ring 30 mm, tube 10.5 mm, axis z), scanned from 16 views at 0.5 mm
(\`scan-sim\`) with no data in a cone from the centre (\`--no-data-cap\`), reconstructed at 1 mm. The cap
error is the distance of the mesh's vertices in that cone to the true surface (\`holefill compare
--cone\`), mean / max in mm; genus/pieces are those of the default. \`diffuse:8\` is volfill's diffusion
(\`ops::diffuse\`, run to convergence, carving held outside) 8 voxels into the unseen space, before the
cut, with flat caps: the diffusion alone.

| shape | VRIP's rule | cut, flat caps | diffuse:8, then the cut | all curved, continuity 1 | all curved, continuity 2 | planar or curved by the rim (default) | genus/pieces |
|---|--:|--:|--:|--:|--:|--:|--:|
${shape_rows}
The scans: scan-to-mesh p90 (mm), the area farther than 2 mm from every scan point (and its share of the mesh), the whole
reconstruction's seconds (2 cores), of which the caps, and the peak memory (MB).

| model | fill | genus | pieces | closed | scan to mesh p90 mm | invented | seconds | caps s | MB |
|---|---|--:|--:|---|--:|--:|--:|--:|--:|
${model_rows}
Cap vertices farther than 2 mm outside the box of the observed vertices (the mesh's vertices on
observed grid edges): bunny ${beyond[bunny.curved]:-n/a} (all curved) and ${beyond[bunny.smooth]:-n/a}
(default); dragon ${beyond[dragon.curved]:-n/a} and ${beyond[dragon.smooth]:-n/a}${before_note}. Each cap's
shape and why is in \`reconstruct --json\`'s \`caps.list\`.

From below: the flat lids, ${was_name}, and the default (planar where a creased, planar rim says the
object stood on something). The cylinder is the flat-bottomed case; the sphere's 40° cap is round.

| | the sphere's 40° cap | the cylinder on a table | the bunny | the dragon |
|---|---|---|---|---|
| flat lids | <img src=\"results/caps_sphere_flat.png\" width=\"180\"> | | <img src=\"results/caps_bunny_flat.png\" width=\"180\"> | <img src=\"results/caps_dragon_flat.png\" width=\"180\"> |
| ${was_name} | | <img src=\"results/caps_cylinder_${was}.png\" width=\"180\"> | <img src=\"results/caps_bunny_${was}.png\" width=\"180\"> | <img src=\"results/caps_dragon_${was}.png\" width=\"180\"> |
| default | <img src=\"results/caps_sphere_smooth.png\" width=\"180\"> | <img src=\"results/caps_cylinder_smooth.png\" width=\"180\"> | <img src=\"results/caps_bunny_smooth.png\" width=\"180\"> | <img src=\"results/caps_dragon_smooth.png\" width=\"180\"> |
<!-- /caps -->"

table=docs/results.md
scripts/replace_section.py "$table" caps "$section"
echo "wrote the caps section of $table" >&2
