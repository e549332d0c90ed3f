/* Homing: find each axis' index pulse and make it position 0.
 *
 * Per axis, psi first then phi:
 *   SEARCH    jog in HOME_DIRECTION at HOME_SPEED (at most 1.25 revolutions) until an index;
 *             a limit switch in the way (debounced by the step tick) reverses the search once,
 *             a second limit or no index at all is a HOMING fault.
 *   STOPPING  brake after the first index.
 *   BACKOFF   move back past the index by the overshoot plus a margin.
 *   APPROACH  creep forward at HOME_SPEED/8 and capture the count at the index edge: always
 *             met from the same side at the same low speed, so it is repeatable to one count.
 *   FINISH    brake; the captured count becomes zero; the step position is re-derived.
 *   CENTER    move to zero and settle there (like any move): HOMED follows. */
#include "core_internal.h"

static void jog(rig_core* core, uint8_t axis, int8_t direction, int64_t steps, int32_t speed) {
  rig_axis* a = &core->axis[axis];
  int64_t target = (int64_t)a->profile.position + direction * steps;
  if (target > INT32_MAX) target = INT32_MAX;
  if (target < INT32_MIN) target = INT32_MIN;
  rig_motion_start_axis(core, axis, (int32_t)target, speed, core->config.axis[axis].accel);
}

static int64_t margin_steps(const rig_axis_config* cfg) { return cfg->steps_per_rev / 720 + 16; }

static void begin_axis(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  const rig_axis_config* cfg = &core->config.axis[axis];
  a->homed = 0;
  a->home_reversed = 0;
  a->home_direction = cfg->home_direction > 0 ? 1 : -1;
  a->index_seen = 0;
  a->home_phase = RIG_HOME_SEARCH;
  jog(core, axis, a->home_direction, (int64_t)cfg->steps_per_rev * 5 / 4, cfg->home_speed);
}

static void begin_next(rig_core* core) {
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (core->homing_mask & (1u << axis)) {
      begin_axis(core, axis);
      return;
    }
  }
}

void rig_homing_start(rig_core* core, uint8_t axis_mask) {
  core->homing_mask = axis_mask;
  begin_next(core);
}

void rig_homing_abort(rig_core* core) {
  core->homing_mask = 0;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) core->axis[axis].home_phase = RIG_HOME_NONE;
}

rig_result rig_core_home(rig_core* core, uint8_t axis_mask) {
  if (rig_safety_faulted(core)) return RIG_ERR_FAULTED;
  if (axis_mask == 0 || axis_mask >= (1u << RIG_AXIS_COUNT)) return RIG_ERR_BAD_ARGUMENT;
  if (rig_motion_busy(core) || core->trigger.phase != RIG_TRIGGER_IDLE) return RIG_ERR_BUSY;
  core->last_host_frame = core->now;
  rig_homing_start(core, axis_mask);
  return RIG_OK;
}

/* The axis was frozen by an input while homing: a limit may reverse the search. */
static void handle_halt(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  const rig_axis_config* cfg = &core->config.axis[axis];
  const uint32_t why = a->profile.halt_input;
  a->profile.halted = 0;
  if (why & RIG_INPUT_ESTOP) {
    rig_safety_fault(core, RIG_FAULT_ESTOP, 0xff);
  } else if (why & RIG_INPUT_DRIVER_FAULT(axis)) {
    rig_safety_fault(core, RIG_FAULT_DRIVER, axis);
  } else if (a->home_phase == RIG_HOME_SEARCH && !a->home_reversed) {
    a->home_reversed = 1;
    a->home_direction = (int8_t)-a->home_direction;
    jog(core, axis, a->home_direction, (int64_t)cfg->steps_per_rev * 5 / 4, cfg->home_speed);
  } else if (a->home_phase == RIG_HOME_SEARCH) {
    rig_safety_fault(core, RIG_FAULT_HOMING, axis);
  } else {
    rig_safety_fault(core, RIG_FAULT_LIMIT, axis);
  }
}

void rig_homing_poll(rig_core* core) {
  if (core->homing_mask == 0) return;
  uint8_t axis = 0;
  while (axis < RIG_AXIS_COUNT && !(core->homing_mask & (1u << axis))) ++axis;
  rig_axis* a = &core->axis[axis];
  const rig_axis_config* cfg = &core->config.axis[axis];
  rig_motion_supervise(core, axis);
  if (core->homing_mask == 0 || a->lag_pending) return; /* faulted, or about to */
  if (a->profile.halted) {
    handle_halt(core, axis);
    return;
  }
  switch ((rig_home_phase)a->home_phase) {
    case RIG_HOME_SEARCH:
      if (a->index_seen) {
        rig_profile_request_stop(&a->profile);
        a->home_phase = RIG_HOME_STOPPING;
      } else if (!a->profile.active) {
        rig_safety_fault(core, RIG_FAULT_HOMING, axis); /* 1.25 revolutions without an index */
      }
      break;
    case RIG_HOME_STOPPING:
      if (!a->profile.active) {
        const int32_t overshoot = a->profile.position - rig_steps_from_counts(
            cfg, (int64_t)a->index_count - a->encoder_zero);
        const int64_t back = (overshoot < 0 ? -overshoot : overshoot) + margin_steps(cfg);
        a->home_backoff = (int32_t)back;
        a->home_phase = RIG_HOME_BACKOFF;
        jog(core, axis, (int8_t)-a->home_direction, back, cfg->home_speed);
      }
      break;
    case RIG_HOME_BACKOFF:
      if (!a->profile.active) {
        a->index_seen = 0;
        a->home_phase = RIG_HOME_APPROACH;
        jog(core, axis, a->home_direction, (int64_t)a->home_backoff + 2 * margin_steps(cfg),
            cfg->home_speed / 8);
      }
      break;
    case RIG_HOME_APPROACH:
      if (a->index_seen) {
        rig_profile_request_stop(&a->profile);
        a->home_phase = RIG_HOME_FINISH;
      } else if (!a->profile.active) {
        rig_safety_fault(core, RIG_FAULT_HOMING, axis); /* the index vanished */
      }
      break;
    case RIG_HOME_FINISH:
      if (!a->profile.active) {
        a->home_index_position = (int32_t)((uint32_t)a->index_count - (uint32_t)a->encoder_zero);
        a->encoder_zero = a->index_count;
        a->homed = 1;
        rig_motion_resync(core, axis);
        a->target = 0;
        a->corrections = 0;
        a->home_phase = RIG_HOME_CENTER;
        rig_motion_start_axis(core, axis, rig_steps_from_counts(cfg, 0), cfg->home_speed, cfg->accel);
      }
      break;
    case RIG_HOME_CENTER:
      if (rig_motion_axis_settle(core, axis)) {
        a->home_phase = RIG_HOME_NONE;
        core->homing_mask = (uint8_t)(core->homing_mask & ~(1u << axis));
        rig_event event;
        rig_event_prepare(core, &event, RIG_EVENT_HOMED);
        event.axis_mask = (uint8_t)(1u << axis);
        event.index_position = a->home_index_position;
        rig_event_push(core, &event);
        if (core->homing_mask != 0) begin_next(core);
      }
      break;
    case RIG_HOME_NONE:
      break;
  }
}
