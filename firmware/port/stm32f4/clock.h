/* System clock: HSE + PLL to 168 MHz, with a bounded fall-back to the internal 16 MHz HSI. */
#ifndef GONIOCAL_CLOCK_H
#define GONIOCAL_CLOCK_H

#include <stdint.h>

typedef enum {
  CLOCK_SOURCE_PLL_HSE = 0, /* the intended 168 MHz from the crystal */
  CLOCK_SOURCE_HSI = 1      /* crystal or PLL did not come up: 16 MHz, a fault to report */
} clock_source;

typedef struct {
  clock_source source;
  uint32_t sysclk_hz;
  uint32_t apb1_hz; /* USART2/3, IWDG-unrelated; APB1 timers run at twice this when divided */
  uint32_t apb2_hz; /* USART1, TIM1, TIM9 */
} clock_tree;

/* Brings up the clocks once at boot. Each ready flag is waited for with a bound, so a dead crystal
 * (or QEMU's netduinoplus2, whose RCC reads 0) leaves the MCU running on HSI instead of hanging;
 * the same image then runs on the board and in QEMU. */
void clock_init(void);
const clock_tree *clock_get(void);

/* Timer kernel clock: the APB clock, doubled when the APB prescaler divides (RM0090 6.2). */
uint32_t clock_apb1_timer_hz(void);
uint32_t clock_apb2_timer_hz(void);

#endif
