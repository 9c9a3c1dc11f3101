#!/bin/bash
# The side-by-side runs of BENCHMARKS.md: one configuration over p01-p10 of benchmark sets,
# 10 s each, pinned to the given cores. Resumable: a problem with a `done` file is skipped.
#
# usage: run.sh CONFIG CPUS [SET...]
#   CONFIG  hpom1 | hpom2 | kairos1 | kairosd | lpg
#   CPUS    taskset's list, e.g. 0 (one core) or 0,1
#   SET     benchmark set folders (default: every set under $BENCH/ipc-200*)
# env: BENCH (default $HPOM_BENCHMARKS or ../shared/benchmarks), HPOM (the hpom binary),
#      VENV (the venv with kairos and lpg, default target/ci-venv), OUT (results folder,
#      default target/side-by-side/CONFIG), LIMIT (seconds, default 10)
set -u
cfg=$1; cpus=$2; shift 2
root=$(cd "$(dirname "$0")/../../.." && pwd)
BENCH=${BENCH:-${HPOM_BENCHMARKS:-$root/../shared/benchmarks}}
HPOM=${HPOM:-$root/target/release/hpom}
VENV=${VENV:-$root/target/ci-venv}
OUT=${OUT:-$root/target/side-by-side/$cfg}
LIMIT=${LIMIT:-10}
sets=("$@")
[ ${#sets[@]} -eq 0 ] && sets=("$BENCH"/ipc-200*/*)
mkdir -p "$OUT"
echo "start $(date -u +%T) $(uptime)" >> "$OUT/log"
for set in "${sets[@]}"; do
  s=$(basename "$(dirname "$set")")/$(basename "$set")
  for i in 01 02 03 04 05 06 07 08 09 10; do
    P=$set/p$i.pddl; D=$set/domain.pddl
    [ -f "$P" ] || continue
    [ -f "$set/p$i-domain.pddl" ] && D=$set/p$i-domain.pddl
    [ -f "$set/domain-p$i.pddl" ] && D=$set/domain-p$i.pddl
    d=$OUT/$s/p$i; [ -f "$d/done" ] && continue
    mkdir -p "$d"; cd "$d" || exit 2
    t0=$(date +%s.%N)
    hard=$((LIMIT + 4))
    case $cfg in
      kairos1) timeout -k 2 $hard taskset -c "$cpus" "$VENV/bin/kairos" solve "$D" "$P" --timeout "$LIMIT" --threads 1 --output "$d/plan" >/dev/null 2>"$d/err" ;;
      kairosd) timeout -k 2 $hard taskset -c "$cpus" "$VENV/bin/kairos" solve "$D" "$P" --timeout "$LIMIT" --output "$d/plan" >/dev/null 2>"$d/err" ;;
      lpg) timeout -k 2 $hard taskset -c "$cpus" "$VENV/platlib/lpg" -o "$D" -f "$P" -n 3 -cputime "$LIMIT" -out "$d/plan" >"$d/out" 2>"$d/err" ;;
      hpom1) timeout -k 2 $hard taskset -c "$cpus" "$HPOM" plan "$D" "$P" --timeout "$LIMIT" --threads 1 >"$d/plan.1" 2>"$d/err" ;;
      hpom2) timeout -k 2 $hard taskset -c "$cpus" "$HPOM" plan "$D" "$P" --timeout "$LIMIT" --threads 2 >"$d/plan.1" 2>"$d/err" ;;
      *) echo "unknown configuration $cfg" >&2; exit 2 ;;
    esac
    echo "rc=$? wall=$(echo "$(date +%s.%N) - $t0" | bc)" > "$d/done"
  done
done
echo "end $(date -u +%T) $(uptime)" >> "$OUT/log"
