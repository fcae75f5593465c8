#!/usr/bin/env bash
# Speed benchmark of the offline simulator (goal: the whole paper scenario set >= 50x real time):
#   scripts/sim_speed.sh [REPEATS]       (default 3)
# Runs all scenarios/paper/*.toml in ONE svoc-sim process (--controller svoc, --no-timeseries, -q), for
# each plant solver (exact, arkode), REPEATS times, and prints the median real-time factor per solver:
# simulated time / summed wall time of the lock-step loops (svoc-sim's "total:" line; excludes process
# start and file parsing), plus the same factor over the whole process wall time for reference.
# Builds svoc-sim if needed (cmake + Ninja into build/, or $BUILD_DIR).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
reps="${1:-3}"
goal=50
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DSVOC_WERROR=ON >/dev/null
fi
cmake --build "$build" --target svoc-sim >/dev/null
sim="$build/rt_app/app/svoc-sim"
cd "$root"
median() { sort -g | awk '{v[NR]=$1} END {if (NR%2) print v[(NR+1)/2]; else print (v[NR/2]+v[NR/2+1])/2}'; }
n=$(ls scenarios/paper/*.toml | wc -l)
echo "sim_speed: $n paper scenarios in one process, controller svoc, $reps runs per solver ($(nproc) cores)"
for solver in exact arkode; do
  loop=(); proc=()
  for ((i = 1; i <= reps; i++)); do
    t0=$(date +%s.%N)
    # (exit 3 = a scenario failed its acceptance: still a timing run)
    line=$( { "$sim" -s scenarios/paper/*.toml --controller svoc --solver "$solver" --no-timeseries -q || [ $? -eq 3 ]; } | grep '^total:')
    t1=$(date +%s.%N)
    # total: 28.600 s simulated in 0.353 s wall: 81.0x real time (svoc, exact)
    simt=$(awk '{print $2}' <<<"$line")
    wall=$(awk '{print $6}' <<<"$line")
    loop+=("$(awk -v s="$simt" -v w="$wall" 'BEGIN {printf "%.2f", s / w}')")
    proc+=("$(awk -v s="$simt" -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", s / (b - a)}')")
    echo "  $solver run $i: $simt s simulated, loop wall $wall s -> ${loop[-1]}x (process: ${proc[-1]}x)"
  done
  m=$(printf '%s\n' "${loop[@]}" | median)
  mp=$(printf '%s\n' "${proc[@]}" | median)
  ok=$(awk -v m="$m" -v g="$goal" 'BEGIN {print (m >= g) ? "meets" : "BELOW"}')
  printf '%-7s median real-time factor: %7.1fx (whole process %.1fx)  %s the %dx goal\n' "$solver" "$m" "$mp" "$ok" "$goal"
done
