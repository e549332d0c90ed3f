/* The firmware's entry points: what a port calls (main loop and ISR hooks).
 *
 * A port's main() does exactly this:
 *
 *     static const rig_port port = { ... };          // see port/port.h
 *     int main(void) {
 *       board_init();                                  // clocks, GPIO, timers, UART, watchdog
 *       rig_firmware_init(&port);                      // reads reset cause, loads defaults
 *       start_step_timer(port.step_tick_hz);           // its ISR calls rig_isr_step_tick()
 *       for (;;) rig_firmware_poll();                  // never blocks; may WFI when it returns
 *     }
 *
 * The firmware is one instance per program (ISRs have no context argument), held in static
 * storage inside the core: no heap. The state machines (motion, homing, settle, trigger,
 * alarms, link) advance only inside rig_firmware_poll(); the ISR hooks do the few things that
 * cannot wait (emit steps, stop on a limit, latch counts, buffer bytes) and set flags.
 *
 * Thread model: rig_firmware_init and rig_firmware_poll run in the main context. Every
 * rig_isr_* hook may preempt the main context but no other rig_isr_* hook needs to preempt
 * it (give them one priority, or at least make the step tick the highest). Each hook is
 * short and never blocks.
 */
#ifndef GONIOCAL_RIG_FIRMWARE_H
#define GONIOCAL_RIG_FIRMWARE_H

#include <stdbool.h>
#include <stdint.h>

#include "port/port.h"

#ifdef __cplusplus
extern "C" {
#endif

/* [MAIN] Bind the port and reset every state machine: defaults configuration, all axes
 * unhomed, drivers enabled, alarm latched if the reset cause was the watchdog. `port` must
 * outlive the firmware (static). Calling it again re-initialises (the sim uses this for a
 * simulated reset). */
void rig_firmware_init(const rig_port* port);

/* [MAIN] Run every state machine once: drain received bytes through the protocol endpoint,
 * execute commands, advance homing/settle/trigger/alarms, transmit responses and events, kick
 * the watchdog, blink the LED. Call it continuously; each call is bounded (no waiting). */
void rig_firmware_poll(void);

/* [MAIN] True while a move, homing or trigger is in progress. The sim runs its virtual clock
 * fast then and at real time otherwise; a port may use it to decide when to sleep. */
bool rig_firmware_busy(void);

/* [ISR] The periodic step timer, at port->step_tick_hz. Advances each axis' trapezoidal
 * profile by one tick, emits at most one step per axis (axis_direction / axis_step), samples
 * the safety inputs while moving and freezes motion on a limit in the direction of travel,
 * E-stop or driver fault. */
void rig_isr_step_tick(void);

/* [ISR] An index pulse of `axis` occurred; `count_at_index` is the encoder count captured in
 * hardware at the pulse. Used by homing; ignored otherwise. */
void rig_isr_encoder_index(uint8_t axis, int32_t count_at_index);

/* [ISR] The trigger output has just risen. `tick` is ticks_now() at the edge (or the timer's
 * capture of it); `count_psi` and `count_phi` are the encoder counts latched at the edge. */
void rig_isr_trigger_edge(uint32_t tick, int32_t count_psi, int32_t count_phi);

/* [ISR] The camera's exposure-active input changed to `active` at `tick` (input capture). */
void rig_isr_exposure_edge(uint32_t tick, bool active);

/* [ISR] One byte arrived on the host serial link. The core buffers it in a ring (512 bytes);
 * on overflow the byte is dropped and counted (the protocol's retransmission recovers). */
void rig_isr_serial_rx(uint8_t byte);

/* [ISR] Any edge on a limit, E-stop or driver-fault input (EXTI). Optional: the step tick
 * samples the inputs anyway; this only shortens the reaction when no step tick is due. */
void rig_isr_safety_input(void);

#ifdef __cplusplus
}
#endif

#endif /* GONIOCAL_RIG_FIRMWARE_H */
