/* Shared between the files of firmware/core only: the pieces of one rig_core. */
#ifndef GONIOCAL_FW_CORE_INTERNAL_H
#define GONIOCAL_FW_CORE_INTERNAL_H

#include "rig/core.h"

/* ---- profile.c: trapezoidal step generation in step-tick time ---------------------------- */
/* [MAIN] Start a profile to `target` microsteps at up to `speed` steps/s with `accel` steps/s^2.
 * The profile must be inactive. */
void rig_profile_start(rig_profile* profile, int32_t target, int32_t speed, int32_t accel,
                       uint32_t step_tick_hz);
/* [ISR] One step tick: returns after at most one step. `stop_inputs` are the RIG_INPUT_* bits
 * that halt this axis in its current direction of travel; `debounce_ticks` how long they must
 * be active. */
void rig_profile_tick(rig_profile* profile, const rig_port* port, uint8_t axis, uint32_t inputs,
                      uint16_t debounce_ticks);
/* [MAIN] Ask a running profile to decelerate to a stop. */
void rig_profile_request_stop(rig_profile* profile);
/* [MAIN] Freeze a profile at once (E-stop): no deceleration. */
void rig_profile_halt(rig_profile* profile, const rig_port* port);
/* The inputs that stop an axis moving in `direction` (+1/-1). */
uint32_t rig_profile_stop_inputs(uint8_t axis, int8_t direction);

/* ---- units ------------------------------------------------------------------------------ */
int32_t rig_steps_from_counts(const rig_axis_config* axis, int64_t counts);
int32_t rig_counts_from_steps(const rig_axis_config* axis, int64_t steps);
/* Encoder count of an axis relative to its zero (the index once homed). */
int32_t rig_axis_encoder(const rig_core* core, uint8_t axis);
uint64_t rig_ms_to_ticks(const rig_core* core, int32_t ms);
uint32_t rig_ticks_to_us(const rig_core* core, uint64_t ticks);

/* ---- events.c ---------------------------------------------------------------------------- */
void rig_event_push(rig_core* core, const rig_event* event);
/* An event stamped with now and both axes' encoder/commanded positions. */
void rig_event_prepare(const rig_core* core, rig_event* event, rig_event_type type);

/* ---- safety.c ---------------------------------------------------------------------------- */
/* Latch `fault` (first one wins), stop motion the way the cause asks, report the event. */
void rig_safety_fault(rig_core* core, rig_fault fault, uint8_t axis);
void rig_safety_poll(rig_core* core);
bool rig_safety_faulted(const rig_core* core);

/* ---- motion.c ---------------------------------------------------------------------------- */
void rig_motion_poll(rig_core* core);
void rig_motion_abort(rig_core* core);
/* Start axis profile to `step_target` at the given rate; resets the per-move supervision. */
void rig_motion_start_axis(rig_core* core, uint8_t axis, int32_t step_target, int32_t speed,
                           int32_t accel);
/* Advances one axis' PROFILE -> SETTLING -> SETTLED (with corrections); true when it has just
 * settled. */
bool rig_motion_axis_settle(rig_core* core, uint8_t axis);
/* Sample velocity and watch following error and stall while the axis moves. */
void rig_motion_supervise(rig_core* core, uint8_t axis);
/* Re-derive the step position from the encoder (after the motor may have been moved by hand). */
void rig_motion_resync(rig_core* core, uint8_t axis);
bool rig_motion_busy(const rig_core* core);
/* A following error is being classified (stall or lag): the state machines wait. */
bool rig_motion_lag_pending(const rig_core* core);

/* ---- homing.c ---------------------------------------------------------------------------- */
void rig_homing_start(rig_core* core, uint8_t axis_mask);
void rig_homing_poll(rig_core* core);
void rig_homing_abort(rig_core* core);

/* ---- trigger.c --------------------------------------------------------------------------- */
void rig_trigger_fire(rig_core* core, uint32_t settle_time_us, uint8_t corrections);
void rig_trigger_poll(rig_core* core);
void rig_trigger_abort(rig_core* core);

#endif
