/* Monotonic time from SysTick: a 1 kHz interrupt plus the counter's sub-millisecond phase. */
#ifndef GONIOCAL_TIMEBASE_H
#define GONIOCAL_TIMEBASE_H

#include <stdint.h>

void timebase_init(uint32_t sysclk_hz);
uint32_t timebase_ms(void);
/* Microseconds since boot (wraps after ~71 minutes; compare with unsigned differences). */
uint32_t timebase_us(void);
uint64_t timebase_us64(void);

#endif
