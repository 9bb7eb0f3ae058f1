#!/usr/bin/env bash
# Runs every libFuzzer target of a -DDEPAL_FUZZ=ON build for N seconds each (one after the other,
# one process each), with a seed corpus made at run time from the real data in ../shared/data
# (override with DEPAL_SHARED_DATA). Corpora and logs go under <build-dir>/fuzz/, never into the
# repository. Fails on any crash, leak, timeout or sanitizer report.
#   scripts/fuzz.sh <build-dir> <seconds> [target ...]     (targets default to all fuzz_* built)
# Prints one line per target: name, executions, corpus size, result.
set -euo pipefail
build=${1:?usage: scripts/fuzz.sh <build-dir> <seconds> [target ...]}
secs=${2:?usage: scripts/fuzz.sh <build-dir> <seconds> [target ...]}
shift 2
repo=$(cd "$(dirname "$0")/.." && pwd)
data=${DEPAL_SHARED_DATA:-$repo/../shared/data}
[ -d "$data" ] || { echo "fuzz: no real data at $data (set DEPAL_SHARED_DATA)" >&2; exit 2; }
work=$(cd "$build" && pwd)/fuzz
mkdir -p "$work"

if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(find "$build/bin" -maxdepth 1 -type f -name 'fuzz_*' -printf '%f\n' | sort)
fi
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no fuzz_* targets in $build/bin" >&2; exit 2; }

# First `n` FLASER lines of a CARMEN log (ranges in m over 180 deg) as SCAN.csv files.
carmen_scans() {
  local log=$1 n=$2 out=$3
  zcat "$log" | awk -v n="$n" -v out="$out" '
    $1 == "FLASER" && k < n {
      f = sprintf("%s/carmen_%d.csv", out, k++); print "angle_deg,range_mm" > f
      m = $2; s = 180 / (m % 2 ? m - 1 : m)
      for (i = 0; i < m; i++) printf "%.2f,%.0f\n", -90 + i * s, $(3 + i) * 1000 > f
      close(f) }'
}

# Seeds per target; a target without a rule starts from an empty corpus.
seed() {
  local target=$1 dir=$2
  case $target in
    fuzz_robot_session)
      # First byte: set-up (bit 1 = token "tok"); then a client's byte stream.
      printf '\x00HELLO\nPICK\nRESULT 1 OK 61.5\nSTATUS\nPICK\nRESULT 2 FAIL\nQUIT\n' >"$dir/dialogue"
      printf '\x02HELLO tok\r\nPICK\r\nRESULT 1 FAIL\r\nPICK\r\nSTATUS\r\n' >"$dir/token_crlf"
      printf '\x05PICK\nPICK\nRESULT 9 OK\nHELLO x\nRESULT 1 OK nan\n\n' >"$dir/errors"
      ;;
    fuzz_scan_csv)
      carmen_scans "$data/carmen/intel-corrected.log.gz" 2 "$dir"
      carmen_scans "$data/carmen/freiburg-079-corrected.log.gz" 1 "$dir"
      ;;
    fuzz_pcd)
      # Real clouds are 640 x 480 (1.8 MB): their headers with the start of the compressed data
      # (refused cleanly: too short), and the real header cut down to 2 x 2 points in each encoding
      # the fuzzer can grow from.
      head -c 65536 "$data/mosd/learn0.pcd" >"$dir/learn0_head.pcd"
      head -c 4096 "$data/kinect_frames/frame_20121214T142255.814212.pcd" >"$dir/kinect_head.pcd"
      local hdr
      hdr=$(head -n 10 "$data/mosd/learn0.pcd" | sed 's/^WIDTH .*/WIDTH 2/; s/^HEIGHT .*/HEIGHT 2/; s/^POINTS .*/POINTS 4/')
      printf '%s\nDATA ascii\n10 0.1 0.2 0.9 4278190335\n10 0.2 0.2 0.9 0\n0 nan nan nan 0\n21 -0.1 0 1.5 16777215\n' \
        "$hdr" >"$dir/learn0_2x2_ascii.pcd"
      { printf '%s\nDATA binary\n' "$hdr"; head -c 80 /dev/zero; } >"$dir/learn0_2x2_binary.pcd"
      ;;
    fuzz_cola)
      # The real LMS111 capture: start-up dialogue and the first scans, and a cut frame.
      head -c 8192 "$data/sick_cola/lms111_from_scanner.cola" >"$dir/lms111_8k.cola"
      head -c 1500 "$data/sick_cola/lms111_from_scanner.cola" >"$dir/lms111_cut.cola"
      ;;
    # No recordings of these files exist: small documented examples.
    fuzz_scene_json)
      printf '{"pallet": {"size_mm": [1200, 800], "base_height_mm": 144},\n "boxes": [%s, %s]}\n' \
        '{"size_mm": [400, 300, 200], "position_mm": [-300, -200, 100], "quaternion_wxyz": [1, 0, 0, 0]}' \
        '{"size_mm": [400, 300, 200], "position_mm": [-300, -200, 300], "quaternion_wxyz": [0.7071, 0, 0, 0.7071], "model": "a"}' \
        >"$dir/scene.json"
      ;;
    fuzz_cell_json)
      printf '{}\n' >"$dir/empty.json"
      printf '{"T_base_pallet": {"position_mm": [1500, 0, -800], "quaternion_wxyz": [1, 0, 0, 0]},\n %s}\n' \
        '"layer_height_mm": 250, "workspace": {"min_mm": [0, -1500, -1000], "max_mm": [3000, 1500, 2000]}, "gripper": {"cup_size_mm": 80}' \
        >"$dir/cell.json"
      ;;
    fuzz_models_json)
      printf '{"models": [{"name": "crate", "size_mm": [400, 300, 250]}, {"name": "b", "size_mm": [1, 2, 3]}]}\n' \
        >"$dir/models.json"
      ;;
    fuzz_pairs_csv)
      printf 'sx_mm,sy_mm,sz_mm,tx_mm,ty_mm,tz_mm\n0,0,0,10,20,30\n100,0,0,10,120,30\n0,100,0,-90,20,30\n' \
        >"$dir/pairs.csv"
      ;;
  esac
}

status=0
for t in "${targets[@]}"; do
  bin="$build/bin/$t"
  [ -x "$bin" ] || { echo "fuzz: $bin not built" >&2; status=1; continue; }
  corpus="$work/corpus/$t"
  mkdir -p "$corpus" "$work/artifacts/$t"
  [ -n "$(ls -A "$corpus")" ] || seed "$t" "$corpus"
  log="$work/$t.log"
  rc=0
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=262144 \
    -print_final_stats=1 -artifact_prefix="$work/artifacts/$t/" "$corpus" >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  files=$(find "$corpus" -type f | wc -l)
  if [ "$rc" -ne 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:' "$log"; then
    echo "$t: FAILED after ${execs:-?} executions (exit $rc); see $log and $work/artifacts/$t/"
    status=1
  else
    echo "$t: ok, ${execs:-?} executions in ${secs} s, corpus $files files"
  fi
done
exit $status
