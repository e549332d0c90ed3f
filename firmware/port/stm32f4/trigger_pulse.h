/* The camera trigger pulse from TIM1_CH1 in one-pulse mode: the output rises delay after the
 * call and falls width later, timed by hardware. The encoder latch at the rising edge is in
 * encoder.c (the pulse is wired back to the encoder timers' CH4). */
#ifndef GONIOCAL_STM32_TRIGGER_PULSE_H
#define GONIOCAL_STM32_TRIGGER_PULSE_H

#include <stdint.h>

/* tick_hz: the unit of delay and width (the core's tick, 1 MHz). */
void trigger_init(uint32_t tick_hz);
/* delay >= 1 and width >= 1 ticks; delay + width up to 65535 ticks at full resolution, longer
 * pulses are timed with a coarser prescaler (resolution = ceil((delay + width) / 65535) ticks). */
void trigger_fire(uint32_t delay_ticks, uint32_t width_ticks);

#endif
