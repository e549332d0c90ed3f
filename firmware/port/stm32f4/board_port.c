/* The rig_port table of this board: thin glue from the core's contract to the drivers. */
#include "board_port.h"

#include "board.h"
#include "bootloader.h"
#include "build_info.h"
#include "encoder.h"
#include "exposure.h"
#include "gpio.h"
#include "reset_cause.h"
#include "rig/firmware.h"
#include "safety_inputs.h"
#include "step_timer.h"
#include "stm32f405_regs.h"
#include "timebase.h"
#include "trigger_pulse.h"
#include "unique_id.h"
#include "usart.h"
#include "watchdog.h"

enum { TICK_HZ = 1000000, STEP_TICK_HZ = 100000 };

static uint32_t ticks_now(void *ctx) {
  (void)ctx;
  return timebase_us();
}

static void axis_enable(void *ctx, uint8_t axis, bool enabled) {
  (void)ctx;
  step_enable(axis, enabled);
}

static void axis_direction(void *ctx, uint8_t axis, bool positive) {
  (void)ctx;
  step_direction(axis, positive);
}

static void axis_step(void *ctx, uint8_t axis) {
  (void)ctx;
  step_pulse(axis);
}

static int32_t port_encoder_count(void *ctx, uint8_t axis) {
  (void)ctx;
  return encoder_count(axis);
}

static uint32_t read_inputs(void *ctx) {
  (void)ctx;
  return safety_inputs_read();
}

static void port_trigger_fire(void *ctx, uint32_t delay_ticks, uint32_t width_ticks) {
  (void)ctx;
  trigger_fire(delay_ticks, width_ticks);
}

static size_t serial_write(void *ctx, const uint8_t *data, size_t len) {
  (void)ctx;
  return usart_write(data, len);
}

static void port_watchdog_kick(void *ctx) {
  (void)ctx;
  watchdog_kick();
}

static rig_reset_cause port_reset_cause(void *ctx) {
  (void)ctx;
  switch (reset_cause_get()->cause) {
    case RESET_CAUSE_POWER_ON: return RIG_RESET_POWER_ON;
    case RESET_CAUSE_PIN: return RIG_RESET_PIN;
    case RESET_CAUSE_BROWN_OUT: return RIG_RESET_BROWN_OUT;
    case RESET_CAUSE_SOFTWARE:
    case RESET_CAUSE_HARD_FAULT: return RIG_RESET_SOFTWARE;
    case RESET_CAUSE_INDEPENDENT_WATCHDOG:
    case RESET_CAUSE_WINDOW_WATCHDOG: return RIG_RESET_WATCHDOG;
    case RESET_CAUSE_LOW_POWER:
    case RESET_CAUSE_UNKNOWN: break;
  }
  return RIG_RESET_UNKNOWN;
}

static void status_led(void *ctx, bool on) {
  (void)ctx;
  gpio_write(BOARD_STATUS_LED, on);
}

static void enter_bootloader(void *ctx) {
  (void)ctx;
  bootloader_request_and_reset();
}

static uint32_t port_irq_save(void *ctx) {
  (void)ctx;
  return irq_save();
}

static void port_irq_restore(void *ctx, uint32_t saved) {
  (void)ctx;
  irq_restore(saved);
}

static rig_board_info board_info;

static const rig_port port = {
    .ctx = 0,
    .tick_hz = TICK_HZ,
    .step_tick_hz = STEP_TICK_HZ,
    .ticks_now = ticks_now,
    .axis_enable = axis_enable,
    .axis_direction = axis_direction,
    .axis_step = axis_step,
    .encoder_count = port_encoder_count,
    .read_inputs = read_inputs,
    .trigger_fire = port_trigger_fire,
    .serial_write = serial_write,
    .watchdog_kick = port_watchdog_kick,
    .reset_cause = port_reset_cause,
    .status_led = status_led,
    .enter_bootloader = enter_bootloader,
    .irq_save = port_irq_save,
    .irq_restore = port_irq_restore,
    .board = &board_info,
};

static uint32_t ticks_now_for_capture(void) { return timebase_us(); }

static void trigger_latched(int32_t count_psi, int32_t count_phi) {
  rig_isr_trigger_edge(timebase_us(), count_psi, count_phi);
}

const rig_port *stm32_port_init(void (*rx_byte)(uint8_t byte)) {
  /* Version and build id come from the stamped record, so identify and a flasher reading the
   * .bin always agree. */
  board_info.board = BOARD_NAME;
  board_info.firmware_version = build_info.firmware_version;
  board_info.build_id = build_info.build_id;
  (void)unique_id_read(board_info.mcu_id);
  board_info.capabilities = 0;
  gpio_set_output(BOARD_STATUS_LED, false);
  step_outputs_init();
  encoder_init(rig_isr_encoder_index, trigger_latched);
  trigger_init(TICK_HZ);
  exposure_init(TICK_HZ, ticks_now_for_capture, rig_isr_exposure_edge);
  safety_inputs_init(rig_isr_safety_input);
  usart_init(BOARD_HOST_BAUD, rx_byte);
  return &port;
}
