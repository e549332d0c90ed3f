/* The image's entry: bring the board up, then run the firmware core forever
 * (the sequence rig/firmware.h prescribes). */
#include "bootloader.h"
#include "build_info.h"
#include "clock.h"
#include "board_port.h"
#include "reset_cause.h"
#include "rig/firmware.h"
#include "step_timer.h"
#include "timebase.h"
#include "usart.h"
#include "watchdog.h"

int main(void) {
  reset_cause_capture(); /* before anything can reset again */
  /* A corrupted image never drives the motors: it waits in the ROM bootloader to be reflashed. */
  if (!build_info_image_intact()) bootloader_request_and_reset();
  clock_init();
  watchdog_start();
  timebase_init(clock_get()->sysclk_hz);
  const rig_port *port = stm32_port_init(rig_isr_serial_rx);
  rig_firmware_init(port);
  step_tick_start(port->step_tick_hz, rig_isr_step_tick);
  for (;;) {
    rig_firmware_poll();
    usart_service();
  }
}
