/* The independent watchdog: started once, never stopped (RM0090 section 21). */
#ifndef GONIOCAL_WATCHDOG_H
#define GONIOCAL_WATCHDOG_H

/* Timeout about 250 ms (LSI 32 kHz nominal, 17..47 kHz: 170..470 ms); frozen while a debugger
 * halts the core. */
void watchdog_start(void);
void watchdog_kick(void);

#endif
