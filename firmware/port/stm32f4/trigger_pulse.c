/* Trigger pulse (RM0090 17.3.15 one-pulse mode on the advanced-control timer TIM1). */
#include "trigger_pulse.h"

#include "board.h"
#include "clock.h"
#include "gpio.h"
#include "stm32f405_regs.h"

static uint32_t timer_counts_per_tick;

void trigger_init(uint32_t tick_hz) {
  RCC->APB2ENR |= RCC_APB2ENR_TIM1EN;
  (void)RCC->APB2ENR;
  timer_counts_per_tick = clock_apb2_timer_hz() / tick_hz;
  TIM1->CR1 = TIM_CR1_OPM | TIM_CR1_URS;
  /* PWM mode 2 counting up: low while CNT < CCR1, high for CNT in [CCR1, ARR], then the update
   * stops the counter (one-pulse mode) at 0, low again. So the edge comes CCR1 counts after the
   * start and the pulse lasts ARR - CCR1 + 1 counts. */
  TIM1->CCMR1 = TIM_CCMR_CCS_OUTPUT | TIM_CCMR_OCM_PWM2;
  TIM1->CCER = TIM_CCER_CCE(1);
  TIM1->CCR1 = 1;
  TIM1->ARR = 2;
  TIM1->BDTR = TIM_BDTR_MOE; /* advanced timers drive no output without MOE */
  TIM1->EGR = TIM_EGR_UG;
  gpio_set_alternate(BOARD_TRIGGER_OUT, BOARD_TRIGGER_AF, GPIO_PULL_DOWN);
}

void trigger_fire(uint32_t delay_ticks, uint32_t width_ticks) {
  if (delay_ticks < 1u) delay_ticks = 1u;
  if (width_ticks < 1u) width_ticks = 1u;
  const uint32_t total = delay_ticks + width_ticks;
  const uint32_t ticks_per_count = (total + 0xFFFEu) / 0xFFFFu; /* 1 unless the pulse is long */
  const uint32_t edge_count = delay_ticks / ticks_per_count;
  const uint32_t rise_at = edge_count > 0u ? edge_count : 1u;
  const uint32_t last_high = total / ticks_per_count - 1u;
  TIM1->PSC = timer_counts_per_tick * ticks_per_count - 1u;
  TIM1->CCR1 = rise_at;
  TIM1->ARR = last_high > rise_at ? last_high : rise_at; /* at least one count high */
  TIM1->EGR = TIM_EGR_UG; /* load PSC, restart from 0 (URS: no update interrupt) */
  TIM1->CR1 |= TIM_CR1_CEN;
}
