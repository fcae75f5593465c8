#!/usr/bin/env bash
# cmake --install into a temporary prefix, then checks what a user of the installed tree relies on:
#   * the layout (bin/, share/svoc-hil/, lib/systemd/system/, include/svoc-hil/, the CMake package);
#   * the systemd unit starts this prefix's svoc-rt;
#   * the prefix moved elsewhere, every program finds its data beside bin/ (never the source tree);
#   * the installed svoc-sim runs a paper case from the installed scenarios and passes its [acceptance]
#     (exit 0, metrics.json "ok": true);
#   * a project outside the tree (tests/install/consumer) builds with find_package(svoc-hil) against the
#     prefix and runs.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR CXX_COMPILER CMAKE_GENERATOR
set -euo pipefail
build=$1 src=$2 cxx=$3 generator=$4
tmp=$(mktemp -d "${TMPDIR:-/tmp}/svoc_install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "install_test: FAILED: $*" >&2
  exit 1
}
run_logged() {  # run_logged LOG CMD...: the command's output shown only if it fails
  local log=$1
  shift
  "$@" >"$log" 2>&1 || { cat "$log" >&2; return 1; }
}

run_logged "$tmp/install.log" cmake --install "$build" --prefix "$tmp/a" || fail "cmake --install $build --prefix $tmp/a"

programs=(svoc-sim svoc-rt svoc-plant svoc-fault svoc-board-emu svoc-envelope svoc-log-report svoc_bus_budget)
for p in "${programs[@]}"; do [[ -x $tmp/a/bin/$p ]] || fail "bin/$p not installed"; done
data=share/svoc-hil
for f in $data/config/svoc.toml $data/config/bench.toml $data/config/scpi/chroma_61800.toml \
         $data/scenarios/paper/fig09_power_step.toml $data/scenarios/README.md $data/svoc_board.dbc \
         $data/scripts/plot_run.py $data/scripts/envelope_plots.py $data/lcm_types/measurement_t.lcm \
         lib/systemd/system/svoc-rt.service include/svoc-hil/rt_app/control/controller.hpp \
         include/svoc-hil/io_drivers/board/can_codec.hpp; do
  [[ -f $tmp/a/$f ]] || fail "$f not installed"
done
cfg=$(find "$tmp/a" -name svoc-hil-config.cmake)
[[ -n $cfg ]] || fail "no svoc-hil-config.cmake installed"
grep -q "^ExecStart=$tmp/a/bin/svoc-rt " "$tmp/a/lib/systemd/system/svoc-rt.service" ||
  fail "svoc-rt.service does not start $tmp/a/bin/svoc-rt: $(grep ExecStart "$tmp/a/lib/systemd/system/svoc-rt.service")"

# Moved: nothing may depend on where it was installed (or on the source tree still being there).
mv "$tmp/a" "$tmp/b"
p=$tmp/b
for prog in svoc-sim svoc-rt svoc-plant svoc-board-emu svoc-envelope svoc-log-report; do
  help=$("$p/bin/$prog" --help) || fail "$prog --help exited $?"
  grep -qF "): $p/$data (installed;" <<<"$help" || fail "$prog --help does not name $p/$data as its installed data folder"
  [[ $help != *"$src"* ]] || fail "$prog --help names the source tree $src"
done
help=$("$p/bin/svoc-fault" --help) || fail "svoc-fault --help exited $?"
grep -qF "data folder $p/$data " <<<"$help" || fail "svoc-fault --help does not name $p/$data"
[[ $help != *"$src"* ]] || fail "svoc-fault --help names the source tree $src"

# A paper case with the installed program, config (its default) and scenario; judged by its [acceptance].
rc=0
(cd "$tmp" && "$p/bin/svoc-sim" -s "$p/$data/scenarios/paper/fig09_power_step.toml" -o "$tmp/fig09" --no-timeseries) || rc=$?
((rc == 0)) || fail "installed svoc-sim on fig09_power_step exited $rc (0 = completed and passed its acceptance)"
/usr/bin/python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["ok"] is True else 1)' \
  "$tmp/fig09/metrics.json" || fail "fig09 metrics.json does not say \"ok\": true"

# A consumer project: find_package(svoc-hil) from the moved prefix, link both libraries, run.
run_logged "$tmp/consumer-configure.log" cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" -G "$generator" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_BUILD_TYPE=Release || fail "consumer: configure"
run_logged "$tmp/consumer-build.log" cmake --build "$tmp/consumer" || fail "consumer: build"
"$tmp/consumer/consumer" || fail "consumer: run exited $?"
echo "install_test: ok (installed, moved, svoc-sim fig09 passed, find_package consumer built and ran)"
