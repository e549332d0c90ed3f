/* SysTick time base (Cortex-M4 generic user guide 4.4). */
#include "timebase.h"

#include "irq_priority.h"
#include "stm32f405_regs.h"

static volatile uint32_t milliseconds;
static uint32_t ticks_per_ms;

void timebase_init(uint32_t sysclk_hz) {
  ticks_per_ms = sysclk_hz / 1000u;
  SYSTICK->LOAD = ticks_per_ms - 1u;
  SYSTICK->VAL = 0;
  SCB->SHP[11] = (uint8_t)(IRQ_PRIORITY_TIMEBASE << 4); /* exception 15 */
  SYSTICK->CTRL = SYSTICK_CTRL_CLKSOURCE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE;
}

void systick_handler(void);
void systick_handler(void) { milliseconds++; }

uint32_t timebase_ms(void) { return milliseconds; }

uint64_t timebase_us64(void) {
  uint32_t ms;
  uint32_t elapsed_ticks;
  /* Re-read when the millisecond count moved under us, so the pair is consistent. */
  do {
    ms = milliseconds;
    elapsed_ticks = ticks_per_ms - 1u - SYSTICK->VAL;
  } while (ms != milliseconds);
  /* A wrap that is pending but not yet serviced shows as a small tick count with the old ms. */
  if ((SCB->ICSR & (1u << 26)) && elapsed_ticks < ticks_per_ms / 2u) ms++;
  return (uint64_t)ms * 1000u + elapsed_ticks * 1000u / ticks_per_ms;
}

uint32_t timebase_us(void) { return (uint32_t)timebase_us64(); }
