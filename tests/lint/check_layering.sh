#!/usr/bin/env bash
# The layering of the tree, checked on the sources and on the built programs:
#   1. no source under plant_hil/ or io_drivers/ includes the controller (rt_app/control/): the plant,
#      the board emulator and the front ends see the controller only over their wire;
#   2. svoc-plant, svoc-board-emu and svoc-fault do not link the controller (libsvoc_control) nor
#      svoc-rt's wiring (libsvoc_rt_node): checked on their link lines (ninja -t commands) and on
#      their symbols (nm: no svoc::control::MakeController nor a controller class, no svoc::app::RtNode);
#   3. svoc-fault does not link SUNDIALS (it loads scenarios, it does not integrate a plant);
#   4. one include root: every #include "..." of a project header (rt_app/, plant_hil/, io_drivers/,
#      tests/) is spelled by its full path from the repository root (only lcm-gen's svoc_lcm/ is not);
#      a test includes helpers of another test folder only from tests/support/;
#   5. no cycle between the source folders (rt_app/<sub>, plant_hil/<sub>, io_drivers/<sub>, the files
#      at the top of io_drivers/), taken from the includes: the direction is rt_app's leaves (common,
#      config, control, runtime, output, scenario, security) <- io_drivers <- plant_hil's model, solver,
#      playback, loopback <- rt_app/param_table <- plant_hil/app, plant_hil/board_emulator and rt_app's
#      sim, fault, app. In particular plant_hil/ includes nothing of rt_app/app, rt_app/sim or
#      rt_app/fault (the programs and the simulator that run the plant), and those leaves include nothing
#      of plant_hil/.
# Usage: check_layering.sh SOURCE_DIR BUILD_DIR   (BUILD_DIR: a Ninja build with the programs built)
# Exit 1 listing every violation; 2 on a usage error.
set -uo pipefail
src=${1:?usage: check_layering.sh SOURCE_DIR BUILD_DIR}
bld=${2:?usage: check_layering.sh SOURCE_DIR BUILD_DIR}
[[ -f $bld/build.ninja ]] || { echo "check_layering: $bld/build.ninja: not a Ninja build directory" >&2; exit 2; }
bad=0
fail() { echo "check_layering: $*"; bad=1; }

# 1. Includes of the controller from the plant and I/O folders (any spelling of the path).
hits=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([./]*rt_app/)?control/' \
         --include='*.cpp' --include='*.hpp' --include='*.h' "$src/plant_hil" "$src/io_drivers" || true)
[[ -z $hits ]] || fail "plant_hil/ or io_drivers/ include the controller:"$'\n'"$hits"

# 4. Folder-relative spellings: an include that does not name a file from the repository root.
while IFS= read -r line; do
  file=${line%%:*}; rest=${line#*:}; lineno=${rest%%:*}
  [[ ${rest#*:} =~ ^[[:space:]]*#[[:space:]]*include[[:space:]]*\"([^\"]+)\" ]] || continue
  inc=${BASH_REMATCH[1]}
  [[ $inc != svoc_lcm/* ]] || continue
  if [[ ! -f $src/$inc ]]; then
    fail "${file#"$src"/}:$lineno: #include \"$inc\" does not resolve from the repository root (spell it by its full path)"
  elif [[ $inc == tests/* && $inc != tests/support/* ]]; then
    dir=${file#"$src"/}; dir=${dir%/*}
    [[ ${inc%/*} == "$dir" ]] || fail "${file#"$src"/}:$lineno: #include \"$inc\": a helper shared between test folders belongs in tests/support/"
  fi
done < <(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' --include='*.cpp' --include='*.hpp' --include='*.h' \
           "$src/rt_app" "$src/plant_hil" "$src/io_drivers" "$src/tests" || true)

# 5. Cycles between the source folders (tsort reports a loop), and the edges that would close the one
# between plant_hil/ and rt_app's simulator and programs.
folder() {  # rt_app/sim/runner.cpp -> rt_app/sim; io_drivers/frontend.hpp -> io_drivers
  local p=${1#"$src"/}
  local top=${p%%/*} rest=${p#*/}
  if [[ $rest == */* ]]; then echo "$top/${rest%%/*}"; else echo "$top"; fi
}
edges=$(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"(rt_app|plant_hil|io_drivers)/' \
          --include='*.cpp' --include='*.hpp' --include='*.h' "$src/rt_app" "$src/plant_hil" "$src/io_drivers" |
        while IFS= read -r line; do
          [[ $line =~ include[[:space:]]*\"([^\"]+)\" ]] || continue
          inc=${BASH_REMATCH[1]}
          a=$(folder "${line%%:*}"); b=$(folder "$src/$inc")
          [[ $a == "$b" ]] || echo "$a $b ${line%%:*}:$inc"
        done | sort -u)
loops=$(awk '{print $1, $2}' <<<"$edges" | sort -u | tsort 2>&1 >/dev/null)
[[ -z $loops ]] || fail "the source folders include each other in a cycle:"$'\n'"$loops"
back=$(awk '($1 ~ /^plant_hil/ && $2 ~ /^rt_app\/(app|sim|fault)$/) ||
            ($1 ~ /^rt_app\/(common|config|control|runtime|output|scenario|security)$/ && $2 ~ /^plant_hil/) {print $3}' <<<"$edges")
[[ -z $back ]] || fail "plant_hil/ includes rt_app's programs or simulator, or a leaf of rt_app includes plant_hil/:"$'\n'"${back//"$src"\//}"

# 2./3. Link lines and symbols of the programs that must not carry the controller.
for prog in plant_hil/app/svoc-plant plant_hil/board_emulator/svoc-board-emu rt_app/app/svoc-fault; do
  name=${prog##*/}
  link=$(ninja -C "$bld" -t commands "$prog" 2>/dev/null | tail -n 1)
  [[ -n $link ]] || { fail "$name: no link command in $bld (ninja -t commands $prog)"; continue; }
  for lib in libsvoc_control.a libsvoc_rt_node.a; do
    grep -qE "(^|[ /])$lib( |$)" <<<"$link" && fail "$name links $lib"
  done
  if [[ $name == svoc-fault ]] && grep -qiE 'sundials' <<<"$link"; then fail "$name links SUNDIALS"; fi
  exe=$bld/$prog
  [[ -x $exe ]] || { fail "$name: $exe not built"; continue; }
  syms=$(nm -C "$exe" 2>/dev/null | grep -E ' [TtWw] ' || true)
  for s in 'svoc::control::MakeController' 'svoc::control::(anonymous namespace)::ControllerBase::' 'svoc::app::RtNode::'; do
    grep -qF "$s" <<<"$syms" && fail "$name carries $s* (nm)"
  done
  if [[ $name == svoc-fault ]] && grep -qE ' (ARKStep|N_V)[A-Za-z]*' <<<"$syms"; then fail "$name carries SUNDIALS symbols (nm)"; fi
done
if ((bad)); then
  echo "check_layering: layering violated (above): the plant side and svoc-fault must not depend on the controller, includes are spelled from the repository root, the folders form no cycle" >&2
  exit 1
fi
echo "check_layering: ok"
