/* Reset cause (RM0090 6.3.21 RCC_CSR) and the hard-fault record. */
#include "reset_cause.h"

#include "stm32f405_regs.h"

#define FAULT_RECORD_MAGIC 0xFA017EC0u

typedef struct {
  uint32_t magic;
  uint32_t pc;
  uint32_t cfsr;
} fault_record;

__attribute__((section(".noinit"))) static volatile fault_record last_fault;
static reset_info info;

static reset_cause cause_from_flags(uint32_t csr) {
  /* A watchdog or software reset also pulses NRST, so PINRSTF is checked after them; POR sets
   * BORRSTF too, so PORRSTF is checked before it. */
  if (csr & RCC_CSR_IWDGRSTF) return RESET_CAUSE_INDEPENDENT_WATCHDOG;
  if (csr & RCC_CSR_WWDGRSTF) return RESET_CAUSE_WINDOW_WATCHDOG;
  if (csr & RCC_CSR_LPWRRSTF) return RESET_CAUSE_LOW_POWER;
  if (csr & RCC_CSR_SFTRSTF) return RESET_CAUSE_SOFTWARE;
  if (csr & RCC_CSR_PORRSTF) return RESET_CAUSE_POWER_ON;
  if (csr & RCC_CSR_BORRSTF) return RESET_CAUSE_BROWN_OUT;
  if (csr & RCC_CSR_PINRSTF) return RESET_CAUSE_PIN;
  return RESET_CAUSE_UNKNOWN;
}

void reset_cause_capture(void) {
  const uint32_t csr = RCC->CSR;
  info.csr_flags = csr & 0xFF000000u;
  info.cause = cause_from_flags(csr);
  if (last_fault.magic == FAULT_RECORD_MAGIC && info.cause == RESET_CAUSE_SOFTWARE) {
    info.cause = RESET_CAUSE_HARD_FAULT;
    info.fault_pc = last_fault.pc;
    info.fault_cfsr = last_fault.cfsr;
  }
  last_fault.magic = 0;
  RCC->CSR |= RCC_CSR_RMVF;
}

const reset_info *reset_cause_get(void) { return &info; }

const char *reset_cause_name(reset_cause cause) {
  switch (cause) {
    case RESET_CAUSE_POWER_ON: return "power-on";
    case RESET_CAUSE_PIN: return "reset pin";
    case RESET_CAUSE_BROWN_OUT: return "brown-out";
    case RESET_CAUSE_SOFTWARE: return "software";
    case RESET_CAUSE_INDEPENDENT_WATCHDOG: return "independent watchdog";
    case RESET_CAUSE_WINDOW_WATCHDOG: return "window watchdog";
    case RESET_CAUSE_LOW_POWER: return "low-power";
    case RESET_CAUSE_HARD_FAULT: return "hard fault";
    case RESET_CAUSE_UNKNOWN: break;
  }
  return "unknown";
}

/* Records where the fault happened from the stacked exception frame, then resets. */
void hard_fault_record_and_reset(const uint32_t *stacked_frame);
void hard_fault_record_and_reset(const uint32_t *stacked_frame) {
  last_fault.pc = stacked_frame[6];
  last_fault.cfsr = SCB->CFSR;
  last_fault.magic = FAULT_RECORD_MAGIC;
  __asm volatile("dsb" ::: "memory");
  SCB->AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
  for (;;) {
  }
}

/* Picks the stack the faulting code used (EXC_RETURN bit 2) and hands its frame over. */
__attribute__((naked)) void hard_fault_handler(void);
void hard_fault_handler(void) {
  __asm volatile(
      "tst lr, #4\n"
      "ite eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "b hard_fault_record_and_reset\n");
}
