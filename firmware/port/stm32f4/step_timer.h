/* Step generation: a periodic step tick (TIM7) that runs the core's motion profiles, and one
 * hardware pulse per step on each axis' STEP pin from a one-pulse timer (TIM3 psi, TIM4 phi). */
#ifndef GONIOCAL_STEP_TIMER_H
#define GONIOCAL_STEP_TIMER_H

#include <stdbool.h>
#include <stdint.h>

typedef void (*step_tick_handler)(void);

/* STEP, DIR and ENABLE pins and the pulse timers; drivers start disabled. */
void step_outputs_init(void);
/* Starts the periodic tick at tick_hz; on_tick runs in the TIM7 interrupt. */
void step_tick_start(uint32_t tick_hz, step_tick_handler on_tick);

/* [ISR] One STEP pulse of fixed width, starting now. */
void step_pulse(uint8_t axis);
void step_direction(uint8_t axis, bool positive);
void step_enable(uint8_t axis, bool enabled);

#endif
