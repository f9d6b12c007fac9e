#!/usr/bin/env bash
# Live flight benchmark (not a timed test): Cyclone DDS publishes two
# PoseStamped streams at 200 Hz for N poses each (default 6000: 30 s) on the
# loopback interface; `catbench record --ros2 --publish` records them.
# Prints catbench's own latency line (a pose's arrival → its estimate's
# publication, p50/p99) and the CPU time of `record` against its wall time.
#
#   cargo build --release && benches/live_dds.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
N="${1:-6000}"
PY="${CATBENCH_PYTHON:-$HOME/.cache/catbench/venv/bin/python}"
BIN="${CARGO_TARGET_DIR:-target}/release/catbench"
DIR="$(mktemp -d)"
trap 'rm -rf "$DIR"' EXIT
export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
DOMAIN=61
mkfifo "$DIR/lab_in"
"$PY" tests/python/dds_lab.py flight "$DIR/lab.json" --a /cf1/pose --b /cf2/pose --count "$N" --listen /catenary/lowest_point --domain $DOMAIN <"$DIR/lab_in" >"$DIR/lab_out" &
LAB=$!
exec 3>"$DIR/lab_in"
# A job started with & has SIGINT ignored; SIGINT's default is restored
# anyway, so the figures were taken as from a shell (SIGTERM ends it cleanly either way).
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "$PY" -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])' "$BIN" record --ros2 -o "$DIR/flight.mcap" --pose-a /cf1/pose --pose-b /cf2/pose \
  --reference hover --cable-length 2 --cable-mass 0.056 --domain $DOMAIN --wait 60 --publish >"$DIR/report" 2>"$DIR/err" &
REC=$!
until grep -q matched "$DIR/lab_out"; do sleep 0.05; done
echo go >&3
start=$(date +%s.%N)
until grep -q received "$DIR/lab_out"; do sleep 0.05; done
end=$(date +%s.%N)
# CPU of record (user + system ticks) while it recorded, from /proc.
ticks=$(awk '{print $14 + $15}' "/proc/$REC/stat")
hz=$(getconf CLK_TCK)
kill -TERM $REC
wait $REC
exec 3>&-
wait $LAB
wall=$(echo "$end - $start" | bc -l)
cpu=$(echo "$ticks / $hz" | bc -l)
cat "$DIR/report"
printf 'record: %.2f s CPU over %.2f s of flight = %.1f %% of one core (2 x 200 Hz, --publish)\n' "$cpu" "$wall" "$(echo "100 * $cpu / $wall" | bc -l)"
