/* The image's entry: bring the board up, then run the firmware core forever. */
#include "board.h"
#include "clock.h"
#include "reset_cause.h"
#include "timebase.h"
#include "usart.h"

static void echo_byte(uint8_t byte) { (void)usart_write(&byte, 1); }

int main(void) {
  reset_cause_capture();
  clock_init();
  timebase_init(clock_get()->sysclk_hz);
  usart_init(BOARD_HOST_BAUD, echo_byte);
  for (;;) {
    usart_service();
    __asm volatile("wfi");
  }
}
