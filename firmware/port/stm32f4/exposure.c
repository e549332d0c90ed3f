/* Exposure-active input capture (RM0090 19.3.4 on TIM9). */
#include "exposure.h"

#include "board.h"
#include "clock.h"
#include "gpio.h"
#include "irq_priority.h"
#include "stm32f405_regs.h"

enum { INPUT_FILTER = 3 };

static exposure_clock clock_now;
static exposure_edge_handler edge_handler;

void exposure_init(uint32_t tick_hz, exposure_clock now, exposure_edge_handler on_edge) {
  clock_now = now;
  edge_handler = on_edge;
  RCC->APB2ENR |= RCC_APB2ENR_TIM9EN;
  (void)RCC->APB2ENR;
  gpio_set_alternate(BOARD_EXPOSURE_IN, BOARD_EXPOSURE_AF, GPIO_PULL_DOWN);
  TIM9->CR1 = 0;
  TIM9->PSC = clock_apb2_timer_hz() / tick_hz - 1u; /* the timer counts core ticks */
  TIM9->ARR = 0xFFFFu;
  TIM9->CCMR1 = TIM_CCMR_CCS_INPUT_TI | TIM_CCMR_ICF(INPUT_FILTER);
  TIM9->CCER = TIM_CCER_CCE(1) | TIM_CCER_CCP(1) | TIM_CCER_CCNP(1); /* both edges */
  TIM9->EGR = TIM_EGR_UG;
  TIM9->SR = 0;
  TIM9->DIER = TIM_DIER_CCIE(1);
  TIM9->CR1 = TIM_CR1_CEN;
  nvic_enable(IRQ_TIM1_BRK_TIM9, IRQ_PRIORITY_CORE_HOOKS);
}

bool exposure_active(void) { return gpio_read(BOARD_EXPOSURE_IN); }

/* The level is read after the capture: an exposure shorter than the interrupt latency (~1 us)
 * shows as two edges of the same level, which the core's exposure check rejects as unconfirmed. */
void tim1_brk_tim9_irq_handler(void);
void tim1_brk_tim9_irq_handler(void) {
  if (!(TIM9->SR & TIM_SR_CCIF(1))) return;
  const uint16_t captured = (uint16_t)TIM9->CCR1;
  const uint16_t elapsed = (uint16_t)((uint16_t)TIM9->CNT - captured);
  const uint32_t tick = clock_now() - elapsed;
  TIM9->SR = ~TIM_SR_CCOF(1);
  if (edge_handler) edge_handler(tick, exposure_active());
}
