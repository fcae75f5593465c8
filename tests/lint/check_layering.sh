#!/usr/bin/env bash
# The layering of the tree, checked on the sources and on the built programs:
#   1. no source under plant_hil/ or io_drivers/ includes the controller (rt_app/control/): the plant,
#      the board emulator and the front ends see the controller only over their wire;
#   2. svoc-plant, svoc-board-emu and svoc-fault do not link the controller (libsvoc_control) nor
#      svoc-rt's wiring (libsvoc_rt_node): checked on their link lines (ninja -t commands) and on
#      their symbols (nm: no svoc::control::MakeController nor a controller class, no svoc::app::RtNode);
#   3. svoc-fault does not link SUNDIALS (it loads scenarios, it does not integrate a plant).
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
  echo "check_layering: layering violated (above): the plant side and svoc-fault must not depend on the controller" >&2
  exit 1
fi
echo "check_layering: ok"
