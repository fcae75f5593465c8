#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang under ASan + UBSan into build-fuzz/ and runs
# each for a while (docs/FUZZING.md).
#   scripts/fuzz.sh [--time S] [--only NAME] [--parallel N] [--no-setup]
#     --time S      seconds per fuzzer (default 60)
#     --only NAME   just this fuzzer (e.g. fuzz_can_codec; repeatable)
#     --parallel N  fuzzers run at once (default 2; the machine has 2 cores)
# The repo's seeds (tests/fuzz/corpus/<name>) are read, never written: new inputs go to the working
# corpus build-fuzz/corpus/<name>; crash-/timeout-/leak-/oom- artifacts to build-fuzz/artifacts/.
# Prints one line per fuzzer (execs, exec/s, cov, corpus, result); exits non-zero on any finding.
set -euo pipefail
cd "$(dirname "$0")/.."
TIME=60
PAR=2
SETUP=1
ONLY=()
while (($#)); do
  case "$1" in
    --time) TIME="$2"; shift 2 ;;
    --only) ONLY+=("$2"); shift 2 ;;
    --parallel) PAR="$2"; shift 2 ;;
    --no-setup) SETUP=0; shift ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

# name:max_len (bytes). Binary inputs hold a few dozen frames / messages; text inputs a whole file.
ALL=(fuzz_can_codec:1024 fuzz_can_error:80 fuzz_serial_codec:1024 fuzz_lcm_measurement:1024
     fuzz_lcm_command:1024 fuzz_lcm_setpoint:1024 fuzz_lcm_grid_event:1024 fuzz_config:16384
     fuzz_scenario:4096 fuzz_scpi:2048 fuzz_units:128)
RUN=()
for e in "${ALL[@]}"; do
  if ((${#ONLY[@]})); then
    for o in "${ONLY[@]}"; do [[ "${e%%:*}" == "$o" ]] && RUN+=("$e"); done
  else
    RUN+=("$e")
  fi
done
((${#RUN[@]})) || { echo "fuzz.sh: no such fuzzer: ${ONLY[*]}" >&2; exit 2; }

((SETUP)) && scripts/setup.sh
B=build-fuzz
t0=$SECONDS
if [[ ! -f $B/build.ninja ]]; then
  cmake -S . -B $B -G Ninja -DSVOC_FUZZ=ON -DSVOC_WERROR=ON -DCMAKE_BUILD_TYPE=Debug \
        -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 >/dev/null
fi
targets=()
for e in "${RUN[@]}"; do targets+=("${e%%:*}"); done
ninja -C $B -j2 "${targets[@]}" >$B/build.log 2>&1 || { tail -50 $B/build.log >&2; echo "fuzz.sh: build failed" >&2; exit 1; }
echo "fuzz.sh: build-fuzz ready in $((SECONDS - t0)) s; ${#RUN[@]} fuzzer(s), ${TIME} s each, $PAR at a time"
mkdir -p $B/artifacts $B/logs

export ASAN_OPTIONS="detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
run_one() {
  local name="$1" max_len="$2"
  local dict=()
  [[ -f tests/fuzz/$name.dict ]] && dict=(-dict=tests/fuzz/$name.dict)
  mkdir -p $B/corpus/$name
  local rc=0
  $B/tests/fuzz/$name $B/corpus/$name tests/fuzz/corpus/$name "${dict[@]}" \
      -max_total_time="$TIME" -timeout=2 -rss_limit_mb=2048 -max_len="$max_len" -print_final_stats=1 \
      -artifact_prefix=$B/artifacts/$name- >$B/logs/$name.log 2>&1 || rc=$?
  echo "$rc" >$B/logs/$name.rc
}

pids=()
for e in "${RUN[@]}"; do
  run_one "${e%%:*}" "${e##*:}" &
  pids+=($!)
  while (($(jobs -rp | wc -l) >= PAR)); do sleep 0.2; done
done
wait

fail=0
printf '%-22s %12s %9s %7s %8s  %s\n' fuzzer execs exec/s cov corpus result
for e in "${RUN[@]}"; do
  n="${e%%:*}"
  log=$B/logs/$n.log
  rc=$(cat $B/logs/$n.rc)
  execs=$(grep -oP 'stat::number_of_executed_units:\s+\K[0-9]+' "$log" | tail -1 || true)
  eps=$(grep -oP 'stat::average_exec_per_sec:\s+\K[0-9]+' "$log" | tail -1 || true)
  cov=$(grep -oP '^#[0-9]+.*\bcov: \K[0-9]+' "$log" | tail -1 || true)
  corp=$(find $B/corpus/$n -type f | wc -l)
  # A timeout on a loaded machine (2 shared cores) may be the machine, not the code: replay the input;
  # if it then runs well within the limit, set it aside as spurious and say so.
  for t in $(find $B/artifacts -maxdepth 1 -name "$n-timeout-*" -type f); do
    if timeout 30 $B/tests/fuzz/$n -timeout=2 -runs=3 "$t" >>$B/logs/$n.replay.log 2>&1; then
      mkdir -p $B/artifacts/spurious && mv "$t" $B/artifacts/spurious/
      echo "fuzz.sh: $n: timeout not reproducible (replayed within 2 s; machine load): $B/artifacts/spurious/${t##*/}" >&2
      [[ "$rc" == 70 ]] && rc=0
    fi
  done
  arts=$(find $B/artifacts -maxdepth 1 -name "$n-*" -type f | wc -l)
  if [[ "$rc" == 0 && "$arts" == 0 ]]; then
    res=ok
  else
    res="FAILED (exit $rc, $arts artifact(s); see $log)"
    fail=1
  fi
  printf '%-22s %12s %9s %7s %8s  %s\n' "$n" "${execs:-?}" "${eps:-?}" "${cov:-?}" "$corp" "$res"
done
if ((fail)); then
  echo "fuzz.sh: FINDINGS: crash / timeout / leak / oom inputs in $B/artifacts/ (reproduce: $B/tests/fuzz/<fuzzer> <file>)" >&2
  grep -h -E "ERROR: (AddressSanitizer|libFuzzer|LeakSanitizer)|runtime error:|invariant violated" $B/logs/*.log | head -20 >&2 || true
  exit 1
fi
echo "fuzz.sh: no findings ($((SECONDS - t0)) s in all)"
