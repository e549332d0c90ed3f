/* Unique-id probe. The bus fault that a read of an unmapped address raises is taken by
 * bus_fault_handler below: during a probe it marks the probe failed and resumes after the load;
 * any other bus fault goes the hard-fault way (record and reset). QEMU ignores CCR.BFHFNMIGN, so
 * the handler, not the fault-ignore bit, is what makes one image work on the chip and in QEMU. */
#include "unique_id.h"

#include "stm32f405_regs.h"

#define UNIQUE_ID_BASE 0x1FFF7A10u
#define SCB_SHCSR_BUSFAULTENA (1u << 17)
#define SCB_CFSR_BUS_FAULT_BITS (0xFFu << 8)

static volatile bool probing;
static volatile bool probe_faulted;

void hard_fault_record_and_reset(const uint32_t *stacked_frame); /* reset_cause.c */

/* Returns past the faulting load: Thumb instructions whose first halfword starts 0b11101,
 * 0b11110 or 0b11111 are 32 bits long, all others 16. */
void bus_fault_resume(uint32_t *stacked_frame);
void bus_fault_resume(uint32_t *stacked_frame) {
  if (!probing) hard_fault_record_and_reset(stacked_frame);
  probe_faulted = true;
  SCB->CFSR = SCB_CFSR_BUS_FAULT_BITS;
  const uint16_t first_halfword = *(const uint16_t *)stacked_frame[6];
  stacked_frame[6] += ((first_halfword & 0xF800u) >= 0xE800u) ? 4u : 2u;
}

__attribute__((naked)) void bus_fault_handler(void);
void bus_fault_handler(void) {
  __asm volatile(
      "tst lr, #4\n"
      "ite eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "push {r4, lr}\n"
      "bl bus_fault_resume\n"
      "pop {r4, pc}\n");
}

static bool probe_words(uint32_t base, uint32_t *out, uint32_t count) {
  SCB->SHCSR |= SCB_SHCSR_BUSFAULTENA;
  probe_faulted = false;
  probing = true;
  __asm volatile("dsb\n isb" ::: "memory");
  for (uint32_t i = 0; i < count; ++i) out[i] = ((const volatile uint32_t *)base)[i];
  __asm volatile("dsb\n isb" ::: "memory");
  probing = false;
  return !probe_faulted;
}

bool unique_id_read(uint8_t out[UNIQUE_ID_BYTES]) {
  uint32_t words[UNIQUE_ID_BYTES / 4u] = {0, 0, 0};
  const bool readable = probe_words(UNIQUE_ID_BASE, words, UNIQUE_ID_BYTES / 4u);
  for (uint32_t i = 0; i < UNIQUE_ID_BYTES; ++i) {
    out[i] = readable ? (uint8_t)(words[i / 4u] >> (8u * (i % 4u))) : 0u;
  }
  return readable;
}
