/* The goniocal rig controller board: pins, crystal and timer assignments. Pins and clocks only;
 * drivers take everything board-specific from here. */
#ifndef GONIOCAL_BOARD_H
#define GONIOCAL_BOARD_H

#include <stdint.h>

#define BOARD_NAME "goniocal-f405"
#define BOARD_ID 1u
#define BOARD_MCU_DEV_ID 0x413u /* DBGMCU_IDCODE.DEV_ID of the STM32F405/407 */
#define BOARD_MCU_NAME "STM32F405RG"

#define BOARD_HSE_HZ 8000000u
#define BOARD_HSI_HZ 16000000u
#define BOARD_SYSCLK_HZ 168000000u

#define BOARD_HOST_BAUD 115200u

/* A pin: GPIO port index (A = 0) and pin number. */
typedef struct {
  uint8_t port;
  uint8_t pin;
} board_pin;

enum { PORT_A, PORT_B, PORT_C, PORT_D, PORT_E };

/* Host link: USART1 (the first -serial of QEMU's netduinoplus2). */
#define BOARD_USART1_TX ((board_pin){PORT_A, 9})
#define BOARD_USART1_RX ((board_pin){PORT_A, 10})
#define BOARD_USART1_AF 7u

/* Axis 0 = psi (outer frame, horizontal axis), axis 1 = phi (inner frame, vertical axis).
 * Encoders sit on the two 32-bit timers in encoder mode; the index pulse is captured on CH3 of the
 * same timer, and CH4 captures the trigger output (wired back on the board) so both encoder
 * counts are latched by hardware at the trigger edge. */
#define BOARD_PSI_ENC_A ((board_pin){PORT_A, 15}) /* TIM2_CH1, AF1 */
#define BOARD_PSI_ENC_B ((board_pin){PORT_B, 3})  /* TIM2_CH2, AF1 */
#define BOARD_PSI_ENC_INDEX ((board_pin){PORT_B, 10}) /* TIM2_CH3, AF1 */
#define BOARD_PSI_ENC_LATCH ((board_pin){PORT_B, 11}) /* TIM2_CH4, AF1 */
#define BOARD_PSI_ENC_AF 1u
#define BOARD_PHI_ENC_A ((board_pin){PORT_A, 0}) /* TIM5_CH1, AF2 */
#define BOARD_PHI_ENC_B ((board_pin){PORT_A, 1}) /* TIM5_CH2, AF2 */
#define BOARD_PHI_ENC_INDEX ((board_pin){PORT_A, 2}) /* TIM5_CH3, AF2 */
#define BOARD_PHI_ENC_LATCH ((board_pin){PORT_A, 3}) /* TIM5_CH4, AF2 */
#define BOARD_PHI_ENC_AF 2u

/* Step pulses: TIM3_CH1 (psi) and TIM4_CH1 (phi) in PWM mode, one pulse per update period. */
#define BOARD_PSI_STEP ((board_pin){PORT_A, 6}) /* TIM3_CH1, AF2 */
#define BOARD_PHI_STEP ((board_pin){PORT_B, 6}) /* TIM4_CH1, AF2 */
#define BOARD_STEP_AF 2u
#define BOARD_PSI_DIR ((board_pin){PORT_C, 0})
#define BOARD_PSI_ENABLE ((board_pin){PORT_C, 1}) /* active low on the driver */
#define BOARD_PHI_DIR ((board_pin){PORT_C, 2})
#define BOARD_PHI_ENABLE ((board_pin){PORT_C, 3})

/* Camera: trigger on TIM1_CH1 (one-pulse mode), exposure-active on TIM9_CH1 (input capture). */
#define BOARD_TRIGGER_OUT ((board_pin){PORT_A, 8}) /* TIM1_CH1, AF1 */
#define BOARD_TRIGGER_AF 1u
#define BOARD_EXPOSURE_IN ((board_pin){PORT_E, 5}) /* TIM9_CH1, AF3 */
#define BOARD_EXPOSURE_AF 3u

/* Safety inputs on EXTI lines 8..14 of port D: normally-closed contacts to ground with pull-ups,
 * so a high level means tripped, and so does a broken wire (see safety_inputs.c). */
#define BOARD_SAFETY_PORT PORT_D
#define BOARD_PSI_LIMIT_NEG_PIN 8u
#define BOARD_PSI_LIMIT_POS_PIN 9u
#define BOARD_PHI_LIMIT_NEG_PIN 10u
#define BOARD_PHI_LIMIT_POS_PIN 11u
#define BOARD_PSI_DRIVER_FAULT_PIN 12u
#define BOARD_PHI_DRIVER_FAULT_PIN 13u
#define BOARD_ESTOP_PIN 14u

#define BOARD_STATUS_LED ((board_pin){PORT_C, 13})

#endif
