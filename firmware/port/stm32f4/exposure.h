/* The camera's exposure-active input on TIM9_CH1, captured on both edges. */
#ifndef GONIOCAL_EXPOSURE_H
#define GONIOCAL_EXPOSURE_H

#include <stdbool.h>
#include <stdint.h>

typedef uint32_t (*exposure_clock)(void);
typedef void (*exposure_edge_handler)(uint32_t tick, bool active);

/* now: the core's tick counter (tick_hz); edges are timestamped in it, back-dated by how long
 * ago the hardware captured them. */
void exposure_init(uint32_t tick_hz, exposure_clock now, exposure_edge_handler on_edge);
bool exposure_active(void);

#endif
