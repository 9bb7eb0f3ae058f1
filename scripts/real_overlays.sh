#!/usr/bin/env bash
# Overlays of every real camera cloud (issue 3's real-data bar): `depal detect --sensor camera
# --up auto --png` on all of ../shared/data/mosd/*.pcd (with the vertex-near-label-boundary score,
# --mosd-labels: label boundaries in magenta, vertices circled cyan / orange / red = on a label
# boundary / only on an object's edge against a camera shadow / neither) and kinect_frames/*.pcd.
# Writes $OUT/mosd/<stem>.{json,png} and $OUT/kinect_frames/<stem>.{json,png} (default OUT =
# $BUILD/real_overlays) and prints the score per mOSD cloud and overall.
# Usage: scripts/real_overlays.sh [BUILD] [OUT]; DEPAL_SHARED_DATA overrides ../shared/data.
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-$BUILD/real_overlays}
DEPAL="$BUILD/bin/depal"
DATA=${DEPAL_SHARED_DATA:-$(dirname "$0")/../../shared/data}
[ -d "$DATA/mosd" ] || { echo "real_overlays: no $DATA/mosd (set DEPAL_SHARED_DATA)" >&2; exit 2; }
MODELS="$OUT/models.json"
mkdir -p "$OUT/mosd" "$OUT/kinect_frames"
# The real clouds have no box models; the 3D generator's two models are searched for (none fit).
echo '{"models": [{"name": "carton", "size_mm": [400, 300, 180]}, {"name": "tray", "size_mm": [300, 200, 120]}]}' >"$MODELS"
"$DEPAL" detect "$DATA"/mosd/*.pcd --models "$MODELS" --sensor camera --up auto --mosd-labels \
  --out-dir "$OUT/mosd" --png 2>&1 | tee "$OUT/mosd/scores.txt"
awk '/vertices within/ {near += $2; all += $4; shadowed += $(NF - 3)} END {if (all) printf "mOSD overall: %d of %d = %.3f; counting camera shadows %d = %.3f\n", near, all, near / all, shadowed, shadowed / all}' \
  "$OUT/mosd/scores.txt" | tee -a "$OUT/mosd/scores.txt"
if [ -d "$DATA/kinect_frames" ]; then
  "$DEPAL" detect "$DATA"/kinect_frames/*.pcd --models "$MODELS" --sensor camera --up auto \
    --out-dir "$OUT/kinect_frames" --png
fi
echo "real_overlays: overlays in $OUT/mosd and $OUT/kinect_frames"
