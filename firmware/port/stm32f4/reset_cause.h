/* Why the MCU last reset: RCC_CSR flags read once at boot, plus a record a hard fault leaves in
 * RAM that survives the reset it triggers. */
#ifndef GONIOCAL_RESET_CAUSE_H
#define GONIOCAL_RESET_CAUSE_H

#include <stdint.h>

typedef enum {
  RESET_CAUSE_POWER_ON = 0,
  RESET_CAUSE_PIN = 1,
  RESET_CAUSE_BROWN_OUT = 2,
  RESET_CAUSE_SOFTWARE = 3,
  RESET_CAUSE_INDEPENDENT_WATCHDOG = 4,
  RESET_CAUSE_WINDOW_WATCHDOG = 5,
  RESET_CAUSE_LOW_POWER = 6,
  RESET_CAUSE_HARD_FAULT = 7,
  RESET_CAUSE_UNKNOWN = 8 /* no flag set (QEMU's RCC reads 0) */
} reset_cause;

typedef struct {
  reset_cause cause;
  uint32_t csr_flags;     /* RCC_CSR bits 24..31 as read at boot */
  uint32_t fault_pc;      /* when cause is RESET_CAUSE_HARD_FAULT: where it happened */
  uint32_t fault_cfsr;    /* SCB_CFSR at the fault */
} reset_info;

/* Reads and clears the flags; call once, early in main. */
void reset_cause_capture(void);
const reset_info *reset_cause_get(void);
const char *reset_cause_name(reset_cause cause);

#endif
