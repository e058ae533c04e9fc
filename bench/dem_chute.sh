#!/usr/bin/env bash
# The DEM chute of ../shared/bench/dem-chute, LAMMPS and debris side by side on the same
# settled state: sphere-steps per second of 5,000 timed steps (after 1,000 warm-up steps),
# LAMMPS with 1 process, debris with 1 and 2 threads, and the ratios. The engines run in
# alternation, ROUNDS times (default 3): this machine's speed drifts by tens of per cent over
# minutes, so each round's ratio compares runs a minute apart, and the medians are quoted.
# Usage: bench/dem_chute.sh [BUILD_DIR] [WORK_DIR]   (needs deploy/setup.sh --bench: lammps)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$here/build}" && pwd)"
work="${2:-$(mktemp -d)}"
rounds="${ROUNDS:-3}"
case_dir="$here/../shared/bench/dem-chute"
command -v lmp > /dev/null || { echo "lmp not found: run deploy/setup.sh --bench" >&2; exit 1; }
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "ROUNDS must be a positive integer" >&2; exit 1; }
mkdir -p "$work"
cp "$case_dir"/lmp_chute_settle.in "$case_dir"/lmp_chute_timed.in "$work"/
cd "$work"
python3 "$case_dir/gen_initial.py" "$work" > /dev/null
echo "settling the chute in LAMMPS (20 tau, untimed) in $work ..."
[ -f chute_settled_lmp.data ] || OMP_NUM_THREADS=1 lmp -in lmp_chute_settle.in > settle.log
: > rounds.txt
for round in $(seq 1 "$rounds"); do
  OMP_NUM_THREADS=1 lmp -in lmp_chute_timed.in > timed.log
  loop=$(grep "^Loop time" timed.log | tail -1 | awk '{print $4}')
  lammps_rate=$(awk -v t="$loop" 'BEGIN { printf "%.3e", 32000 * 5000 / t }')
  echo "round $round: LAMMPS, 1 process: Loop time $loop s for 5000 steps: $lammps_rate sphere-steps/s"
  "$build/bench/bench_dem" chute_settled_lmp.data 5000 1000 | tee debris.log
  # One line per round: LAMMPS' rate, then debris' at 1 and 2 threads.
  awk -v l="$lammps_rate" '/sphere-steps\/s/ {
    for (i = 1; i <= NF; ++i) if ($i == "sphere-steps/s;") r[$4] = $(i - 1) }
    END { print l, r[1], r[2] }' debris.log >> rounds.txt
done
# Per round: debris 1 thread / LAMMPS and debris 2 threads / debris 1 thread; then medians.
awk '{ one = $2 / $1; two = $3 / $2;
       printf "round %d: LAMMPS %.3e, debris 1 thread %.3e (%.2f times LAMMPS), 2 threads %.3e (%.2f times 1 thread)\n",
              NR, $1, $2, one, $3, two }' rounds.txt
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "median of $rounds rounds: debris 1 thread / LAMMPS 1 process $(awk '{ printf "%.3f\n", $2 / $1 }' rounds.txt | median)," \
  "debris 2 threads / 1 thread $(awk '{ printf "%.3f\n", $3 / $2 }' rounds.txt | median)"
