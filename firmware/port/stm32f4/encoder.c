/* Encoder interface mode with index and latch capture (RM0090 18.3.12, 18.3.5). */
#include "encoder.h"

#include "board.h"
#include "gpio.h"
#include "irq_priority.h"
#include "stm32f405_regs.h"

/* Input filter 0b0011: 8 samples at f_CK_INT; rejects glitches below ~100 ns at 84 MHz while
 * passing edges of a 10 MHz interpolated encoder. */
enum { INPUT_FILTER = 3 };

typedef struct {
  tim_regs *timer;
  uint32_t irq;
  board_pin a, b, index, latch;
  uint32_t af;
} encoder_hw;

static const encoder_hw encoders[2] = {
    {TIM2, IRQ_TIM2, BOARD_PSI_ENC_A, BOARD_PSI_ENC_B, BOARD_PSI_ENC_INDEX, BOARD_PSI_ENC_LATCH,
     BOARD_PSI_ENC_AF},
    {TIM5, IRQ_TIM5, BOARD_PHI_ENC_A, BOARD_PHI_ENC_B, BOARD_PHI_ENC_INDEX, BOARD_PHI_ENC_LATCH,
     BOARD_PHI_ENC_AF},
};
static encoder_index_handler index_handler;
static encoder_latch_handler latch_handler;

static void init_encoder(const encoder_hw *hw) {
  tim_regs *timer = hw->timer;
  gpio_set_alternate(hw->a, hw->af, GPIO_PULL_UP);
  gpio_set_alternate(hw->b, hw->af, GPIO_PULL_UP);
  gpio_set_alternate(hw->index, hw->af, GPIO_PULL_DOWN);
  gpio_set_alternate(hw->latch, hw->af, GPIO_PULL_DOWN);

  timer->CR1 = 0;
  timer->SMCR = TIM_SMCR_SMS_ENCODER3; /* count on both edges of both channels: x4 */
  const uint32_t input = TIM_CCMR_CCS_INPUT_TI | TIM_CCMR_ICF(INPUT_FILTER);
  timer->CCMR1 = input | (input << 8);  /* CH1 = A, CH2 = B */
  timer->CCMR2 = input | (input << 8);  /* CH3 = index, CH4 = trigger latch */
  timer->CCER = TIM_CCER_CCE(3) | TIM_CCER_CCE(4); /* rising edges; CH1/CH2 polarity non-inverted */
  timer->ARR = 0xFFFFFFFFu;
  timer->CNT = 0;
  timer->SR = 0;
  timer->DIER = TIM_DIER_CCIE(3) | TIM_DIER_CCIE(4);
  timer->CR1 = TIM_CR1_CEN;
}

void encoder_init(encoder_index_handler on_index, encoder_latch_handler on_latch) {
  index_handler = on_index;
  latch_handler = on_latch;
  RCC->APB1ENR |= RCC_APB1ENR_TIM2EN | RCC_APB1ENR_TIM5EN;
  (void)RCC->APB1ENR;
  for (uint8_t axis = 0; axis < 2; ++axis) {
    init_encoder(&encoders[axis]);
    nvic_enable(encoders[axis].irq, IRQ_PRIORITY_CORE_HOOKS);
  }
}

int32_t encoder_count(uint8_t axis) { return (int32_t)encoders[axis].timer->CNT; }

static void service(uint8_t axis) {
  tim_regs *timer = encoders[axis].timer;
  const uint32_t status = timer->SR;
  if (status & TIM_SR_CCIF(3)) {
    const int32_t at_index = (int32_t)timer->CCR3; /* reading CCR3 clears CC3IF */
    if (index_handler) index_handler(axis, at_index);
  }
  /* Both CH4 captured the same trigger edge; psi's interrupt reports the pair, and clears
   * phi's flag by reading its capture, whichever interrupt comes first. */
  if (status & TIM_SR_CCIF(4)) {
    const int32_t psi = (int32_t)TIM2->CCR4;
    const int32_t phi = (int32_t)TIM5->CCR4;
    if (latch_handler) latch_handler(psi, phi);
  }
  timer->SR = ~(TIM_SR_CCOF(3) | TIM_SR_CCOF(4)); /* a missed capture is simply the next one */
}

void tim2_irq_handler(void);
void tim2_irq_handler(void) { service(0); }

void tim5_irq_handler(void);
void tim5_irq_handler(void) { service(1); }
