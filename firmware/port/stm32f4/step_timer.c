/* Step tick and step pulses (RM0090 sections 17 and 19: one-pulse mode, PWM mode 2). */
#include "step_timer.h"

#include "board.h"
#include "clock.h"
#include "gpio.h"
#include "irq_priority.h"
#include "stm32f405_regs.h"

/* Stepper drivers want a STEP high time of about 1..2.5 us; 2.5 us suits the slowest common
 * ones and still allows 200 kHz step rates. */
enum { STEP_PULSE_NS = 2500 };

typedef struct {
  tim_regs *timer;
  board_pin step, dir, enable;
} axis_outputs;

static const axis_outputs axes[2] = {
    {TIM3, BOARD_PSI_STEP, BOARD_PSI_DIR, BOARD_PSI_ENABLE},
    {TIM4, BOARD_PHI_STEP, BOARD_PHI_DIR, BOARD_PHI_ENABLE},
};
static step_tick_handler tick_handler;

/* Output inactive while CNT < CCR1 = 1, active for CNT in [1, ARR] (ARR counts); the update at
 * ARR stops the counter (OPM) at 0, so each CEN write gives exactly one pulse. */
static void init_pulse_timer(tim_regs *timer) {
  const uint32_t timer_hz = clock_apb1_timer_hz();
  const uint32_t pulse_counts = (uint32_t)((uint64_t)timer_hz * STEP_PULSE_NS / 1000000000u);
  timer->CR1 = TIM_CR1_OPM;
  timer->PSC = 0;
  timer->CCR1 = 1;
  timer->ARR = pulse_counts > 1u ? pulse_counts : 1u;
  timer->CCMR1 = TIM_CCMR_CCS_OUTPUT | TIM_CCMR_OCM_PWM2;
  timer->CCER = TIM_CCER_CCE(1);
  timer->EGR = TIM_EGR_UG;
}

void step_outputs_init(void) {
  RCC->APB1ENR |= RCC_APB1ENR_TIM3EN | RCC_APB1ENR_TIM4EN;
  (void)RCC->APB1ENR;
  for (uint8_t axis = 0; axis < 2; ++axis) {
    gpio_set_output(axes[axis].enable, true); /* the drivers' ENABLE is active low: off */
    gpio_set_output(axes[axis].dir, false);
    init_pulse_timer(axes[axis].timer);
    gpio_set_alternate(axes[axis].step, BOARD_STEP_AF, GPIO_PULL_NONE);
  }
}

void step_tick_start(uint32_t tick_hz, step_tick_handler on_tick) {
  tick_handler = on_tick;
  RCC->APB1ENR |= RCC_APB1ENR_TIM7EN;
  (void)RCC->APB1ENR;
  const uint32_t timer_hz = clock_apb1_timer_hz();
  TIM7->PSC = 0;
  TIM7->ARR = (timer_hz + tick_hz / 2u) / tick_hz - 1u;
  TIM7->CR1 = TIM_CR1_URS; /* only overflow raises the interrupt, not the UG below */
  TIM7->EGR = TIM_EGR_UG;
  TIM7->SR = 0;
  TIM7->DIER = TIM_DIER_UIE;
  nvic_enable(IRQ_TIM7, IRQ_PRIORITY_STEP_TICK);
  TIM7->CR1 |= TIM_CR1_CEN;
}

void tim7_irq_handler(void);
void tim7_irq_handler(void) {
  TIM7->SR = ~TIM_SR_UIF;
  if (tick_handler) tick_handler();
}

void step_pulse(uint8_t axis) {
  tim_regs *timer = axes[axis].timer;
  if (!(timer->CR1 & TIM_CR1_CEN)) timer->CR1 |= TIM_CR1_CEN; /* else the last pulse is still high */
}

void step_direction(uint8_t axis, bool positive) { gpio_write(axes[axis].dir, positive); }

void step_enable(uint8_t axis, bool enabled) { gpio_write(axes[axis].enable, !enabled); }
