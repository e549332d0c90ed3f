/* Limit switches, driver-fault lines and the E-stop chain on EXTI lines 8..14 of port D. */
#ifndef GONIOCAL_SAFETY_INPUTS_H
#define GONIOCAL_SAFETY_INPUTS_H

#include <stdint.h>

typedef void (*safety_edge_handler)(void);

void safety_inputs_init(safety_edge_handler on_edge);
/* [ISR] RIG_INPUT_* bits (port/port.h), 1 = tripped, exposure-active included. */
uint32_t safety_inputs_read(void);

#endif
