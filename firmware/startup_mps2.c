/* Minimal startup for qemu-system-arm -machine mps2-an386 (Cortex-M4F): vector table, .data copy, .bss zero,
 * FPU enable, stack painting (to measure the stack high-water mark), then main(). Symbols from mps2_an386.ld. */
#include <stdint.h>

extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_limit, __stack_top;
extern int main(void);
extern void fw_put(const char* s);
extern void fw_exit(int ok) __attribute__((noreturn));

#define STACK_PAINT 0xC0FFEE5Au

void Reset_Handler(void) __attribute__((noreturn));
void Default_Handler(void) __attribute__((noreturn));

__attribute__((section(".vectors"), used)) void (*const vector_table[16])(void) = {
    (void (*)(void))(&__stack_top), Reset_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler,
    Default_Handler};

void Default_Handler(void) {
  fw_put("fault: unexpected exception\n");
  fw_exit(0);
}

unsigned fw_stack_used(void) {
  const uint32_t* p = &__stack_limit;
  while (p < &__stack_top && *p == STACK_PAINT) ++p;
  return (unsigned)((const char*)&__stack_top - (const char*)p);
}

void Reset_Handler(void) {
  uint32_t* src = &__data_load;
  for (uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  /* CPACR: full access to CP10 and CP11 (the FPU). */
  *(volatile uint32_t*)0xE000ED88u |= (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");
  /* Paint the stack below the current frame (this function uses a few words). */
  uint32_t here;
  __asm volatile("mov %0, sp" : "=r"(here));
  for (uint32_t* p = &__stack_limit; p < (uint32_t*)(here - 64u); ++p) *p = STACK_PAINT;
  main();
  fw_exit(0);
}
