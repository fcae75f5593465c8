// A minimal Cortex-M4F start-up for the core's freestanding build and its bench under QEMU
// (mps2-an386): vector table, .bss cleared, the FPU enabled, main(); memcpy / memset (which the
// compiler may call for struct copies) and ARM semihosting for the bench's output and exit. No C
// library, no heap: the link is -nostdlib, so any other dependency of the core fails it.
#include <stddef.h>
#include <stdint.h>

extern "C" {
extern uint32_t __bss_start, __bss_end, __stack_top;
int main();

// Word-wise while both are aligned, then the tail bytes (as a C library's does).
void* memcpy(void* d, const void* s, size_t n) {
  auto* dp = static_cast<uint8_t*>(d);
  const auto* sp = static_cast<const uint8_t*>(s);
  if (((reinterpret_cast<uintptr_t>(d) | reinterpret_cast<uintptr_t>(s)) & 3u) == 0) {
    for (; n >= 4; n -= 4, dp += 4, sp += 4) *reinterpret_cast<uint32_t*>(dp) = *reinterpret_cast<const uint32_t*>(sp);
  }
  while (n--) *dp++ = *sp++;
  return d;
}
void* memset(void* d, int c, size_t n) {
  auto* dp = static_cast<uint8_t*>(d);
  while (n--) *dp++ = static_cast<uint8_t>(c);
  return d;
}

// ARM semihosting (BKPT 0xAB): r0 = operation, r1 = argument.
static int Semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
void SemihostWrite(const char* s) { Semihost(0x04, s); }  // SYS_WRITE0
// SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exits 0) or ADP_Stopped_RunTimeErrorUnknown (exits 1).
[[noreturn]] void SemihostExit(int code) {
  for (;;) Semihost(0x18, reinterpret_cast<const void*>(code == 0 ? 0x20026u : 0x20023u));
}

[[noreturn]] void Reset_Handler() {
  for (uint32_t* p = &__bss_start; p < &__bss_end; ++p) *p = 0;
  volatile uint32_t* cpacr = reinterpret_cast<volatile uint32_t*>(0xE000ED88u);
  *cpacr |= 0xFu << 20;  // CP10, CP11: full access (the FPU)
  __asm__ volatile("dsb\n isb");
  SemihostExit(main());
}
[[noreturn]] void Fault_Handler() { SemihostExit(3); }

__attribute__((section(".vectors"), used)) const void* const kVectors[16] = {
    &__stack_top, reinterpret_cast<const void*>(&Reset_Handler), reinterpret_cast<const void*>(&Fault_Handler),
    reinterpret_cast<const void*>(&Fault_Handler), reinterpret_cast<const void*>(&Fault_Handler),
    reinterpret_cast<const void*>(&Fault_Handler), reinterpret_cast<const void*>(&Fault_Handler)};
}
