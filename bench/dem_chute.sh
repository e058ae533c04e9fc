#!/usr/bin/env bash
# The DEM chute of ../shared/bench/dem-chute, LAMMPS and debris side by side on the same
# settled state: sphere-steps per second of 5,000 timed steps (after 1,000 warm-up steps),
# LAMMPS with 1 process, debris with 1 and 2 threads, and the ratio.
# Usage: bench/dem_chute.sh [BUILD_DIR] [WORK_DIR]   (needs deploy/setup.sh --bench: lammps)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$here/build}" && pwd)"
work="${2:-$(mktemp -d)}"
case_dir="$here/../shared/bench/dem-chute"
command -v lmp > /dev/null || { echo "lmp not found: run deploy/setup.sh --bench" >&2; exit 1; }
mkdir -p "$work"
cp "$case_dir"/lmp_chute_settle.in "$case_dir"/lmp_chute_timed.in "$work"/
cd "$work"
python3 "$case_dir/gen_initial.py" "$work" > /dev/null
echo "settling the chute in LAMMPS (20 tau, untimed) in $work ..."
[ -f chute_settled_lmp.data ] || OMP_NUM_THREADS=1 lmp -in lmp_chute_settle.in > settle.log
OMP_NUM_THREADS=1 lmp -in lmp_chute_timed.in > timed.log
loop=$(grep "^Loop time" timed.log | tail -1 | awk '{print $4}')
lammps_rate=$(awk -v t="$loop" 'BEGIN { printf "%.3e", 32000 * 5000 / t }')
echo "LAMMPS, 1 process: Loop time $loop s for 5000 steps: $lammps_rate sphere-steps/s"
"$build/bench/bench_dem" chute_settled_lmp.data 5000 1000 | tee debris.log
awk -v l="$lammps_rate" '/sphere-steps\/s/ {
  for (i = 1; i <= NF; ++i) if ($i == "sphere-steps/s;") r = $(i - 1);
  printf "ratio debris / LAMMPS (1 process), %s %s: %.2f\n", $4, $5, r / l }' debris.log
