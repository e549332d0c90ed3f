/* Independent watchdog. */
#include "watchdog.h"

#include <stdint.h>

#include "stm32f405_regs.h"

enum { PRESCALER_DIV32 = 3, RELOAD_250MS = 250, UPDATE_POLL_LIMIT = 100000 };
#define DBGMCU_APB1_FZ (*(volatile uint32_t *)0xE0042008u)
#define DBG_IWDG_STOP (1u << 12)

void watchdog_start(void) {
  DBGMCU_APB1_FZ |= DBG_IWDG_STOP;
  IWDG->KR = IWDG_KEY_START; /* also starts the LSI */
  IWDG->KR = IWDG_KEY_ACCESS;
  IWDG->PR = PRESCALER_DIV32; /* 32 kHz / 32 = 1 kHz */
  IWDG->RLR = RELOAD_250MS;
  /* PVU/RVU clear once the values reached the LSI domain; bounded, the old values are safe. */
  for (uint32_t i = 0; i < UPDATE_POLL_LIMIT && IWDG->SR != 0u; ++i) {
  }
  IWDG->KR = IWDG_KEY_RELOAD;
}

void watchdog_kick(void) { IWDG->KR = IWDG_KEY_RELOAD; }
