#!/usr/bin/env bash
# The board's portable core (io_drivers/board/core) for a Cortex-M4F:
#   1. cross-compiles it freestanding with Debian's arm-none-eabi-g++ (-ffreestanding -fno-exceptions
#      -fno-rtti, hard float) and links it -nostdlib against a tiny start-up (no C library, no heap:
#      an undefined symbol fails the link), then checks nm for allocation, exception and RTTI symbols
#      and for double-precision soft-float helpers (float32 only), and prints arm-none-eabi-size;
#   2. with --cost: runs the bench (port/cortex_m4/bench.cpp) under qemu-system-arm -M mps2-an386
#      one instruction per translation block and traces every executed instruction
#      (-singlestep -d exec,nochain), then board_core_cycles.py counts the instructions of each
#      sample and weights them with the Cortex-M4 cycle timings; fails above 25 % of 50 us at
#      168 MHz (2100 cycles).
# Usage: board_core_m4.sh SOURCE_DIR OUT_DIR [--cost]      Exit 0 ok, 1 failed (naming what), 2 usage.
set -uo pipefail
src=${1:?usage: board_core_m4.sh SOURCE_DIR OUT_DIR [--cost]}
out=${2:?usage: board_core_m4.sh SOURCE_DIR OUT_DIR [--cost]}
cost=${3:-}
fail() { echo "board_core_m4: FAILED: $*" >&2; exit 1; }
for t in arm-none-eabi-g++ arm-none-eabi-nm arm-none-eabi-size arm-none-eabi-objdump; do
  command -v "$t" >/dev/null || fail "$t not found (Debian package gcc-arm-none-eabi, scripts/setup.sh)"
done
mkdir -p "$out" || fail "cannot create $out"
core=$src/io_drivers/board/core
port=$core/port/cortex_m4
flags=(-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -ffreestanding -fno-exceptions -fno-rtti
       -fno-threadsafe-statics -fno-math-errno -O2 -std=c++20 -Wall -Wextra -Wconversion -Wdouble-promotion
       -Werror -I"$src")
objs=()
for f in "$core/board_core.cpp" "$core/split_loop.cpp" "$core/board_regulator.cpp" "$core/board_qsg.cpp" "$core/split_frames.cpp" "$core/split_board.cpp" "$port/startup.cpp" "$port/bench.cpp"; do
  o=$out/$(basename "${f%.cpp}").o
  arm-none-eabi-g++ "${flags[@]}" -c "$f" -o "$o" || fail "$f does not compile freestanding for the Cortex-M4F"
  objs+=("$o")
done
elf=$out/board_core_bench.elf
arm-none-eabi-g++ "${flags[@]}" -nostdlib -T "$port/mps2_an386.ld" "${objs[@]}" -lgcc -o "$elf" \
  || fail "the core does not link -nostdlib (a dependency beyond the start-up's memcpy / memset)"
bad=$(arm-none-eabi-nm "$out/board_core.o" "$out/split_loop.o" "$out/board_regulator.o" "$out/board_qsg.o" "$out/split_frames.o" "$out/split_board.o" "$elf" |
      grep -E ' [UTtWw] (malloc|free|calloc|realloc|_Znw|_Zna|_Zdl|_Zda|__cxa_|__gxx_personality|_Unwind|_ZTI|_ZTV|__aeabi_d|printf|abort|__errno)' || true)
[[ -z $bad ]] || fail "forbidden symbols (heap, exceptions, RTTI, double soft-float, libc):"$'\n'"$bad"
echo "board_core_m4: the core compiles and links freestanding for the Cortex-M4F (-nostdlib, no heap / exceptions / RTTI / double)"
echo "board_core_m4: size (arm-none-eabi-size; the core's objects, then the bench image with start-up and bench):"
arm-none-eabi-size "$out/board_core.o" "$out/split_loop.o" "$out/board_regulator.o" "$out/board_qsg.o" "$out/split_frames.o" "$out/split_board.o" "$elf" || fail "arm-none-eabi-size"
[[ $cost == --cost ]] || exit 0

command -v qemu-system-arm >/dev/null || fail "qemu-system-arm not found (scripts/setup.sh)"
trace=$out/trace.log
rm -f "$trace"
timeout 300 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$elf" -singlestep -d exec,nochain -D "$trace" \
  > "$out/qemu.out" 2>&1
rc=$?
cat "$out/qemu.out"
((rc == 0)) || fail "the bench under QEMU exited $rc (a trip or a fault)"
arm-none-eabi-objdump -d --no-show-raw-insn "$elf" > "$out/bench.dis" || fail "objdump"
arm-none-eabi-objdump -d "$elf" > "$out/bench_raw.dis" || fail "objdump"
python3 "$src/tests/io_drivers/board/board_core_cycles.py" "$trace" "$out/bench_raw.dis" 2100
rc=$?
rm -f "$trace"
((rc == 0)) || fail "the per-sample cost does not fit 25 % of the 50 us sample at 168 MHz (2100 cycles)"
