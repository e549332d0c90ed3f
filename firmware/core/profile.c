/* Trapezoidal step generation in step-tick time (a DDA with a Q32 velocity).
 *
 * Velocity and acceleration are fixed-point "steps per tick" with 32 fractional bits, so one
 * addition per tick integrates position with no drift. Braking starts when the remaining
 * distance is no larger than the distance spent accelerating: acceleration and deceleration
 * use the same rate, so the profile is symmetric and needs no division in the ISR. Near the
 * end the velocity is clamped to the speed reached after one step from rest, so a profile
 * never creeps towards its last step. */
#include "core_internal.h"

static uint32_t q32_rate(int64_t per_second, uint32_t step_tick_hz) {
  uint64_t q = ((uint64_t)per_second << 32) / step_tick_hz;
  return q > 0x80000000u ? 0x80000000u : (uint32_t)q;
}

static uint32_t isqrt64(uint64_t x) {
  uint64_t r = 0, bit = (uint64_t)1 << 62;
  while (bit > x) bit >>= 2;
  while (bit != 0) {
    if (x >= r + bit) {
      x -= r + bit;
      r = (r >> 1) + bit;
    } else {
      r >>= 1;
    }
    bit >>= 2;
  }
  return (uint32_t)r;
}

void rig_profile_start(rig_profile* profile, int32_t target, int32_t speed, int32_t accel,
                       uint32_t step_tick_hz) {
  profile->max_velocity = q32_rate(speed, step_tick_hz);
  /* accel / hz^2 in Q32, computed in two divisions to keep precision without overflow. */
  uint64_t a = (((uint64_t)accel << 32) / step_tick_hz) / step_tick_hz;
  profile->accel = a == 0 ? 1u : (uint32_t)a;
  /* v after one step from rest: v^2 = 2 a (in steps, ticks) -> v_q32 = sqrt(2 a_q32 2^32). */
  uint32_t first_step = isqrt64((uint64_t)profile->accel << 33);
  profile->min_velocity = first_step < profile->max_velocity ? first_step : profile->max_velocity;
  profile->target = target;
  profile->stop_request = 0;
  profile->halted = 0;
  profile->halt_input = 0;
  profile->debounce = 0;
  profile->velocity = 0;
  profile->phase = 0;
  profile->accel_steps = 0;
  profile->active = 1; /* last: from here on the step tick owns the profile */
}

void rig_profile_request_stop(rig_profile* profile) { profile->stop_request = 1; }

void rig_profile_halt(rig_profile* profile, const rig_port* port) {
  uint32_t saved = port->irq_save(port->ctx);
  profile->active = 0;
  profile->velocity = 0;
  profile->target = profile->position;
  port->irq_restore(port->ctx, saved);
}

uint32_t rig_profile_stop_inputs(uint8_t axis, int8_t direction) {
  return RIG_INPUT_ESTOP | RIG_INPUT_DRIVER_FAULT(axis) |
         (direction > 0 ? RIG_INPUT_LIMIT_POS(axis) : RIG_INPUT_LIMIT_NEG(axis));
}

static void finish(rig_profile* profile) {
  profile->active = 0;
  profile->velocity = 0;
  profile->target = profile->position;
}

void rig_profile_tick(rig_profile* profile, const rig_port* port, uint8_t axis, uint32_t inputs,
                      uint16_t debounce_ticks) {
  if (!profile->active) return;
  const int32_t remaining = profile->target - profile->position;
  const int8_t wanted = remaining > 0 ? 1 : -1;
  /* At rest the axis is about to travel the wanted way; moving, the way it goes. */
  int8_t travel = wanted;
  if (profile->velocity != 0) travel = profile->direction;
  const uint32_t stopping = inputs & rig_profile_stop_inputs(axis, travel);
  if (stopping != 0) {
    if (++profile->debounce >= debounce_ticks) {
      profile->halt_input = stopping;
      profile->halted = 1;
      finish(profile);
      return;
    }
  } else {
    profile->debounce = 0;
  }

  uint32_t v = profile->velocity;
  bool accelerating = false;
  if (profile->stop_request || remaining == 0) {
    if (v <= profile->min_velocity) {
      finish(profile);
      return;
    }
    v -= v - profile->min_velocity < profile->accel ? v - profile->min_velocity : profile->accel;
  } else if (wanted != profile->direction) {
    if (v > profile->min_velocity) {
      v -= v - profile->min_velocity < profile->accel ? v - profile->min_velocity : profile->accel;
    } else {
      /* Turn around: set DIR now, step no earlier than the next tick (setup time). */
      profile->direction = wanted;
      port->axis_direction(port->ctx, axis, wanted > 0);
      profile->velocity = 0;
      profile->phase = 0;
      profile->accel_steps = 0;
      return;
    }
  } else {
    const int32_t distance = remaining > 0 ? remaining : -remaining;
    if (distance <= profile->accel_steps) {
      v = v > profile->min_velocity + profile->accel ? v - profile->accel : profile->min_velocity;
    } else if (v < profile->max_velocity) {
      v = profile->max_velocity - v > profile->accel ? v + profile->accel : profile->max_velocity;
      if (v < profile->min_velocity) v = profile->min_velocity;
      accelerating = true;
    }
  }
  profile->velocity = v;
  const uint64_t sum = (uint64_t)profile->phase + v;
  profile->phase = (uint32_t)sum;
  if ((sum >> 32) != 0 && profile->position != profile->target && !profile->stop_request) {
    profile->position += profile->direction;
    port->axis_step(port->ctx, axis);
    if (accelerating) ++profile->accel_steps;
  } else if ((sum >> 32) != 0 && profile->stop_request) {
    /* Braking on request: keep stepping in the current direction while speed remains. */
    profile->position += profile->direction;
    profile->target = profile->position;
    port->axis_step(port->ctx, axis);
  }
}
