/* Safety inputs through EXTI (RM0090 12.2, SYSCFG_EXTICR). Every contact is normally closed to
 * ground with a pull-up, so an open contact and a broken wire both read high = tripped. */
#include "safety_inputs.h"

#include "board.h"
#include "exposure.h"
#include "gpio.h"
#include "irq_priority.h"
#include "port/port.h"
#include "stm32f405_regs.h"

typedef struct {
  uint8_t pin;
  uint32_t rig_bit;
} safety_line;

static const safety_line lines[] = {
    {BOARD_PSI_LIMIT_NEG_PIN, RIG_INPUT_LIMIT_NEG(RIG_AXIS_PSI)},
    {BOARD_PSI_LIMIT_POS_PIN, RIG_INPUT_LIMIT_POS(RIG_AXIS_PSI)},
    {BOARD_PHI_LIMIT_NEG_PIN, RIG_INPUT_LIMIT_NEG(RIG_AXIS_PHI)},
    {BOARD_PHI_LIMIT_POS_PIN, RIG_INPUT_LIMIT_POS(RIG_AXIS_PHI)},
    {BOARD_PSI_DRIVER_FAULT_PIN, RIG_INPUT_DRIVER_FAULT(RIG_AXIS_PSI)},
    {BOARD_PHI_DRIVER_FAULT_PIN, RIG_INPUT_DRIVER_FAULT(RIG_AXIS_PHI)},
    {BOARD_ESTOP_PIN, RIG_INPUT_ESTOP},
};
enum { LINE_COUNT = sizeof lines / sizeof lines[0] };

static safety_edge_handler edge_handler;
static uint32_t line_mask;

void safety_inputs_init(safety_edge_handler on_edge) {
  edge_handler = on_edge;
  RCC->APB2ENR |= RCC_APB2ENR_SYSCFGEN;
  (void)RCC->APB2ENR;
  for (uint32_t i = 0; i < LINE_COUNT; ++i) {
    const uint32_t pin = lines[i].pin;
    gpio_set_input((board_pin){BOARD_SAFETY_PORT, (uint8_t)pin}, GPIO_PULL_UP);
    const uint32_t shift = 4u * (pin % 4u);
    volatile uint32_t *exticr = &SYSCFG->EXTICR[pin / 4u];
    *exticr = (*exticr & ~(0xFu << shift)) | ((uint32_t)BOARD_SAFETY_PORT << shift);
    line_mask |= 1u << pin;
  }
  EXTI->RTSR |= line_mask; /* both edges: tripping and recovering are both news */
  EXTI->FTSR |= line_mask;
  EXTI->PR = line_mask;
  EXTI->IMR |= line_mask;
  nvic_enable(IRQ_EXTI9_5, IRQ_PRIORITY_CORE_HOOKS);
  nvic_enable(IRQ_EXTI15_10, IRQ_PRIORITY_CORE_HOOKS);
}

uint32_t safety_inputs_read(void) {
  const uint32_t levels = GPIO_PORT(BOARD_SAFETY_PORT)->IDR;
  uint32_t active = 0;
  for (uint32_t i = 0; i < LINE_COUNT; ++i) {
    if (levels & (1u << lines[i].pin)) active |= lines[i].rig_bit;
  }
  if (exposure_active()) active |= RIG_INPUT_EXPOSURE;
  return active;
}

static void service(void) {
  const uint32_t pending = EXTI->PR & line_mask;
  EXTI->PR = pending;
  if (pending && edge_handler) edge_handler();
}

void exti9_5_irq_handler(void);
void exti9_5_irq_handler(void) { service(); }

void exti15_10_irq_handler(void);
void exti15_10_irq_handler(void) { service(); }
