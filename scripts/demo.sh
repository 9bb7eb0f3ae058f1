#!/usr/bin/env bash
# make demo: simulate a layered pallet, unload it, write a report under build/demo/.
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/demo"
mkdir -p "$OUT"
echo "demo: not yet wired (see README)" >&2
exit 1
