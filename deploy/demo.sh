#!/usr/bin/env bash
# The main job: start debrisd on its embedded defaults, submit the example flume, watch it to
# the end with a progress bar, print where the results are, stop the daemon.
set -euo pipefail
build=${BUILD:-build}
data=${DEBRIS_DATA:-debris-data}
scenario=${1:-examples/flume.json}

mkdir -p "$data"
rm -f "$data/debrisd.address"  # a previous run's: wait for this daemon's own
echo "debrisd: data in $data, log in $data/debrisd.log"
"$build/debrisd" --data "$data" 2>>"$data/debrisd.log" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon 2>/dev/null || true' EXIT

# The daemon writes its address once it listens.
for _ in $(seq 1 100); do
  [ -s "$data/debrisd.address" ] && break
  kill -0 $daemon 2>/dev/null || { echo "debrisd did not start" >&2; exit 1; }
  sleep 0.1
done
export DEBRIS_SERVER=$(cat "$data/debrisd.address")
"$build/debris" submit "$scenario" --watch
