/* The STM32F4 implementation of the core's hardware contract (port/port.h). */
#ifndef GONIOCAL_STM32_BOARD_PORT_H
#define GONIOCAL_STM32_BOARD_PORT_H

#include "port/port.h"

/* Brings up every peripheral the table drives (after clock_init and timebase_init) and returns
 * the table. Serial bytes go to rx_byte from the USART interrupt. */
const rig_port *stm32_port_init(void (*rx_byte)(uint8_t byte));

#endif
