#!/bin/bash
# Usage: benches/alternate.sh N BIN...
#
# Runs each catbench binary N times in turn (BIN1, BIN2, ..., BIN1, ...) on
# the lab bench's hour bag and prints, per binary, the median wall time in ms
# (bash's EPOCHREALTIME around the run; /usr/bin/time's %e has 10 ms steps)
# with its quartiles, and the median CPU time (user + system, s). Only runs
# alternated like this are comparable on a shared machine. The inputs are
# `benches/lab_bags.py target/lab-bench-3600 3600`'s (cargo bench --bench
# lab_data writes them too).
set -euo pipefail
N=$1; shift
cd "$(dirname "$0")/.."
bag=target/lab-bench-3600
raw=$(mktemp); t=$(mktemp); trap 'rm -f "$raw" "$t"' EXIT
for _ in $(seq "$N"); do
  for b in "$@"; do
    t0=$EPOCHREALTIME
    /usr/bin/time -f "%U %S" -o "$t" "$b" replay "$bag/mcap" --pose-a /cf1/pose --pose-b /cf2/pose \
      --cable-length 2 --cable-mass 0.056 -q --json /dev/null --reference "$bag/ref.csv" >/dev/null 2>&1
    t1=$EPOCHREALTIME
    read -r u s < "$t"
    echo "$b $t0 $t1 $u $s" | awk '{printf "%s %.3f %.2f\n", $1, ($3 - $2) * 1000, $4 + $5}' >> "$raw"
  done
done
for b in "$@"; do
  awk -v b="$b" '$1 == b {print $2}' "$raw" | sort -n |
    awk -v n="$b" '{a[NR]=$1} END {printf "%s: wall median %.1f ms (quartiles %.1f, %.1f), ", n, a[int((NR+1)/2)], a[int((NR+3)/4)], a[int((3*NR+1)/4)]}'
  awk -v b="$b" '$1 == b {print $3}' "$raw" | sort -n |
    awk '{a[NR]=$1} END {printf "CPU median %.2f s (%d runs)\n", a[int((NR+1)/2)], NR}'
done
