#!/usr/bin/env bash
# make demo: simulate a layered pallet and unload it with the layer2d flow (paper 001), then a
# mixed pallet with the sweep3d flow (paper 000); both HTML reports go under $BUILD/demo/.
set -euo pipefail
BUILD=${1:-build}
DEPAL="$BUILD/bin/depal"
OUT="$BUILD/demo"
# The detectors of issues 2 and 3 (--perception real); DEPAL_DEMO_PERCEPTION=oracle runs the cell
# on the simulator's ground truth instead, for comparison.
PERCEPTION=${DEPAL_DEMO_PERCEPTION:-real}
mkdir -p "$OUT"
"$DEPAL" simulate-pallet --mode layer2d --seed 7 --out "$OUT/layered.json"
"$DEPAL" run --scene "$OUT/layered.json" --mode layer2d --perception "$PERCEPTION" \
  --report "$OUT/layer2d"
"$DEPAL" simulate-pallet --mode sweep3d --seed 7 --out "$OUT/mixed.json"
"$DEPAL" run --scene "$OUT/mixed.json" --mode sweep3d --perception "$PERCEPTION" \
  --report "$OUT/sweep3d"
echo "demo: open $OUT/layer2d/report.html and $OUT/sweep3d/report.html"
