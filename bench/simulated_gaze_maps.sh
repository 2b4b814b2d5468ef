#!/usr/bin/env bash
# Per-face saliency maps of a simulated eye-tracking study for simplify_bench's meshes, made the
# way the README's study makes one: the training-free map as the observers' attention, 30
# simulated observers walking around the turning mesh (texsal simulate), and the fixation map
# (texsal gaze). Writes OUT/<mesh file stem>.csv for `simplify_bench RUNS SAMPLES STRENGTH OUT`.
#
#   bench/simulated_gaze_maps.sh OUT [PARTICIPANTS=30]
#
# Needs build/texsal; the meshes come from $TEXSAL_BENCH_ASSETS, a folder laid out as
# tests/data/meshes (default: tests/data/meshes itself; meshes missing there are left out).
set -euo pipefail
out=${1:?usage: bench/simulated_gaze_maps.sh OUT [PARTICIPANTS]}
participants=${2:-30}
root=$(cd "$(dirname "$0")/.." && pwd)
texsal="$root/build/texsal"
data=${TEXSAL_BENCH_ASSETS:-$root/tests/data/meshes}
[ -x "$texsal" ] || { echo "simulated_gaze_maps.sh: $texsal is missing; build first (scripts/test)" >&2; exit 1; }
meshes=(
  keenan-crane/blub/blub_textured.obj
  keenan-crane/bob/bob_tri.obj
  gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb
  gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp.gltf
  gltf-sample-assets/MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf
  gltf-sample-assets/SheenChair/glTF/SheenChair.gltf
  sweethome3d/boyStanding/boyStanding.obj
  sweethome3d/bulldog/bulldog.obj
  sweethome3d/doll/doll.obj
  sweethome3d/girlStanding/girlStanding.obj
  sweethome3d/hamburger/hamburger.obj
  sweethome3d/horse/horse.obj
  sweethome3d/teddyBear/teddyBear.obj
  gltf-sample-assets/ToyCar/glTF/ToyCar.gltf
)
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for rel in "${meshes[@]}"; do
  mesh="$data/$rel"
  if [ ! -f "$mesh" ]; then echo "($rel: not in $data, left out)"; continue; fi
  name=$(basename "$rel")
  name=${name%.*}
  "$texsal" predict "$mesh" -o "$work/$name.attention.csv" > /dev/null 2>&1
  "$texsal" simulate "$mesh" --attention "$work/$name.attention.csv" \
    --participants "$participants" -o "$work/$name.logs" > /dev/null 2>&1
  "$texsal" gaze --stimulus "$work/$name.logs/stimulus.json" "$work/$name.logs"/participant_*.csv \
    -o "$work/$name.gaze" > /dev/null 2>&1
  cp "$work/$name.gaze/saliency.csv" "$out/$name.csv.tmp"
  mv "$out/$name.csv.tmp" "$out/$name.csv"
  echo "$out/$name.csv ($participants simulated observers)"
done
