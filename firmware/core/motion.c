/* Moves: coordinated or sequential profiles, supervision while moving, settle detection with
 * closed-loop correction from the encoder.
 *
 * Per axis: PROFILE (steps issued; following error and stall watched) -> SETTLING (encoder
 * must stay within SETTLE_WINDOW of the target and slower than SETTLE_VELOCITY for
 * SETTLE_DWELL; if it comes to rest outside the window, a correction profile of the measured
 * error is issued, at most CORRECTION_TRIES times) -> SETTLED. A move is settled when all its
 * axes are; then the SETTLED event goes out (and a trigger, with TRIGGER_ON_SETTLE). */
#include "core_internal.h"

#define VELOCITY_SAMPLE_MS 5
#define LAG_CLASSIFY_MS 50

static int64_t abs64(int64_t v) { return v < 0 ? -v : v; }

bool rig_motion_busy(const rig_core* core) {
  if (core->move_active || core->homing_mask != 0) return true;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (core->axis[axis].profile.active) return true;
  }
  return false;
}

void rig_motion_start_axis(rig_core* core, uint8_t axis, int32_t step_target, int32_t speed,
                           int32_t accel) {
  rig_axis* a = &core->axis[axis];
  a->stall_since = core->now;
  a->stall_steps = a->profile.position;
  a->stall_encoder = rig_axis_encoder(core, axis);
  a->phase = RIG_AXIS_PROFILE;
  rig_profile_start(&a->profile, step_target, speed < 1 ? 1 : speed, accel < 1 ? 1 : accel,
                    core->port->step_tick_hz);
}

void rig_motion_resync(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  const int32_t encoder = rig_axis_encoder(core, axis);
  a->profile.position = rig_steps_from_counts(&core->config.axis[axis], encoder);
  a->profile.target = a->profile.position;
  a->target = encoder;
}

void rig_motion_abort(rig_core* core) {
  core->move_active = 0;
  core->move_mask = 0;
  core->stop_mask = 0;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    core->axis[axis].phase = RIG_AXIS_IDLE;
    core->axis[axis].queued = 0;
    core->axis[axis].lag_pending = 0;
  }
}

bool rig_motion_lag_pending(const rig_core* core) {
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (core->axis[axis].lag_pending) return true;
  }
  return false;
}

void rig_motion_supervise(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  const rig_axis_config* cfg = &core->config.axis[axis];
  const int32_t encoder = rig_axis_encoder(core, axis);
  const uint64_t dt = core->now - a->last_sample;
  if (dt >= rig_ms_to_ticks(core, VELOCITY_SAMPLE_MS)) {
    a->velocity = (int32_t)(((int64_t)(encoder - a->last_encoder) * core->port->tick_hz) /
                            (int64_t)dt);
    a->last_encoder = encoder;
    a->last_sample = core->now;
  }
  if (a->lag_pending) {
    /* Following error seen LAG_CLASSIFY_MS ago, axes braking since: if the encoder has followed
     * less than half of the steps issued since, the motor stalled (or the encoder died); else
     * the frame lags. The table's ringing cannot fake either within that time. */
    if (core->now - a->lag_since < rig_ms_to_ticks(core, LAG_CLASSIFY_MS)) return;
    const int64_t commanded_moved =
        abs64(rig_counts_from_steps(cfg, (int64_t)a->profile.position - a->lag_steps));
    const int64_t encoder_moved = abs64((int64_t)encoder - a->lag_encoder);
    a->lag_pending = 0;
    rig_safety_fault(core,
                     encoder_moved * 2 < commanded_moved ? RIG_FAULT_STALL
                                                         : RIG_FAULT_FOLLOWING_ERROR,
                     axis);
    return;
  }
  const int32_t commanded = rig_counts_from_steps(cfg, a->profile.position);
  if (abs64((int64_t)encoder - commanded) > cfg->following_error) {
    a->lag_pending = 1;
    a->lag_since = core->now;
    a->lag_encoder = encoder;
    a->lag_steps = a->profile.position;
    for (uint8_t other = 0; other < RIG_AXIS_COUNT; ++other) {
      rig_profile_request_stop(&core->axis[other].profile);
    }
    return;
  }
  if (!a->profile.active) return;
  if (core->now - a->stall_since >= rig_ms_to_ticks(core, cfg->stall_time)) {
    /* Over one STALL_TIME window the encoder must show at least a quarter of the motion the
     * steps asked for, once that motion is clearly above the settle window. */
    const int64_t expected =
        abs64(rig_counts_from_steps(cfg, (int64_t)a->profile.position - a->stall_steps));
    const int64_t seen = abs64((int64_t)encoder - a->stall_encoder);
    if (expected > 8 * (int64_t)cfg->settle_window + 16 && seen * 4 < expected) {
      rig_safety_fault(core, RIG_FAULT_STALL, axis);
      return;
    }
    a->stall_since = core->now;
    a->stall_steps = a->profile.position;
    a->stall_encoder = encoder;
  }
}

static void start_towards_target(rig_core* core, uint8_t axis, int32_t speed, int32_t accel) {
  const int32_t steps = rig_steps_from_counts(&core->config.axis[axis], core->axis[axis].target);
  rig_motion_start_axis(core, axis, steps, speed, accel);
}

static void start_coordinated(rig_core* core) {
  int64_t distance[RIG_AXIS_COUNT] = {0};
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(core->move_mask & (1u << axis))) continue;
    const int32_t steps = rig_steps_from_counts(&core->config.axis[axis], core->axis[axis].target);
    distance[axis] = abs64((int64_t)steps - core->axis[axis].profile.position);
  }
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(core->move_mask & (1u << axis))) continue;
    /* Same profile shape on every axis: each axis' rate is scaled by its share of the
     * distance, and the common rate is the one no axis' limit forbids. */
    int64_t speed = core->config.axis[axis].max_speed, accel = core->config.axis[axis].accel;
    for (uint8_t other = 0; other < RIG_AXIS_COUNT; ++other) {
      if (other == axis || distance[other] == 0 || distance[axis] == 0) continue;
      const int64_t s = core->config.axis[other].max_speed * distance[axis] / distance[other];
      const int64_t acc = core->config.axis[other].accel * distance[axis] / distance[other];
      if (s < speed) speed = s;
      if (acc < accel) accel = acc;
    }
    start_towards_target(core, axis, (int32_t)speed, (int32_t)accel);
  }
}

rig_result rig_core_move(rig_core* core, const rig_move_request* request) {
  if (rig_safety_faulted(core)) return RIG_ERR_FAULTED;
  if (request->axis_mask == 0 || request->axis_mask >= (1u << RIG_AXIS_COUNT)) {
    return RIG_ERR_BAD_ARGUMENT;
  }
  if (rig_motion_busy(core) || core->trigger.phase != RIG_TRIGGER_IDLE) return RIG_ERR_BUSY;
  int32_t target[RIG_AXIS_COUNT];
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(request->axis_mask & (1u << axis))) continue;
    const rig_axis* a = &core->axis[axis];
    if (!a->homed) return RIG_ERR_NOT_HOMED;
    const int64_t t = request->relative ? (int64_t)a->target + request->counts[axis]
                                        : (int64_t)request->counts[axis];
    if (t < core->config.axis[axis].soft_limit_min || t > core->config.axis[axis].soft_limit_max) {
      return RIG_ERR_OUT_OF_RANGE;
    }
    target[axis] = (int32_t)t;
  }
  core->move_mask = request->axis_mask;
  core->move_active = 1;
  core->last_host_frame = core->now; /* a command is a sign of life: the heartbeat starts now */
  core->trigger_when_settled =
      (uint8_t)(request->trigger_when_settled || core->config.trigger_on_settle);
  bool first = true;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_axis* a = &core->axis[axis];
    if (!(request->axis_mask & (1u << axis))) continue;
    a->target = target[axis];
    a->corrections = 0;
    a->settle_time_us = 0;
    a->phase = RIG_AXIS_IDLE;
    a->queued = core->config.move_mode == 1 && !first;
    if (core->config.move_mode == 1 && first) {
      const rig_axis_config* cfg = &core->config.axis[axis];
      start_towards_target(core, axis, cfg->max_speed, cfg->accel);
    }
    first = false;
  }
  if (core->config.move_mode == 0) start_coordinated(core);
  return RIG_OK;
}

rig_result rig_core_stop(rig_core* core) {
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_profile_request_stop(&core->axis[axis].profile);
  }
  rig_homing_abort(core);
  rig_motion_abort(core);
  /* Each target becomes the commanded position where the axis comes to rest (track_stop), so
   * the next relative move starts from there; until then the axis is braking (busy). */
  core->stop_mask = (uint8_t)((1u << RIG_AXIS_COUNT) - 1u);
  return RIG_OK;
}

/* After STOP: an axis' target is where its braking profile ended. */
static void track_stop(rig_core* core) {
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_axis* a = &core->axis[axis];
    if ((core->stop_mask & (1u << axis)) && !a->profile.active) {
      a->target = rig_counts_from_steps(&core->config.axis[axis], a->profile.position);
      core->stop_mask = (uint8_t)(core->stop_mask & ~(1u << axis));
    }
  }
}

/* Tracks whether the axis is at rest: the encoder's spread (max - min) has stayed within the
 * settle window since rest_since. Ringing larger than the window restarts the interval. */
static void track_rest(rig_core* core, rig_axis* a, int32_t encoder, int32_t window) {
  if (a->rest_since == 0) {
    a->rest_since = core->now;
    a->rest_min = a->rest_max = encoder;
    return;
  }
  if (encoder < a->rest_min) a->rest_min = encoder;
  if (encoder > a->rest_max) a->rest_max = encoder;
  if ((int64_t)a->rest_max - a->rest_min > window) {
    a->rest_since = core->now;
    a->rest_min = a->rest_max = encoder;
  }
}

/* The SETTLING phase of one axis; returns true once it is settled. */
static bool settle_axis(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  const rig_config* cfg = &core->config;
  const int32_t window = cfg->axis[axis].settle_window;
  const int32_t encoder = rig_axis_encoder(core, axis);
  const int32_t error = a->target - encoder;
  const bool in_window = abs64(error) <= window;
  const bool still = abs64(a->velocity) <= cfg->settle_velocity;
  const uint64_t dwell = rig_ms_to_ticks(core, cfg->settle_dwell);
  track_rest(core, a, encoder, window);
  a->in_window_since = in_window && still ? (a->in_window_since ? a->in_window_since : core->now)
                                          : 0;
  if (a->in_window_since && core->now - a->in_window_since >= dwell) {
    a->phase = RIG_AXIS_SETTLED;
    a->settle_time_us = rig_ticks_to_us(core, core->now - a->profile_end);
    return true;
  }
  if (core->now >= a->settle_deadline) {
    rig_safety_fault(core, RIG_FAULT_NOT_SETTLED, axis);
    return false;
  }
  /* At rest outside the window: step by the error the encoder measures from the middle of the
   * residual oscillation (gear error, backlash, lost microsteps), at a gentle speed so the
   * correction itself hardly rings. */
  const int64_t centre = ((int64_t)a->rest_min + a->rest_max) / 2;
  const int64_t rest_error = (int64_t)a->target - centre;
  if (core->now - a->rest_since >= dwell && abs64(rest_error) > window) {
    if (a->corrections >= cfg->correction_tries) {
      rig_safety_fault(core, RIG_FAULT_NOT_SETTLED, axis);
      return false;
    }
    ++a->corrections;
    const rig_axis_config* acfg = &cfg->axis[axis];
    const int32_t delta = rig_steps_from_counts(acfg, rest_error);
    rig_motion_start_axis(core, axis, a->profile.position + delta, acfg->home_speed / 8,
                          acfg->accel);
  }
  return false;
}

bool rig_motion_axis_settle(rig_core* core, uint8_t axis) {
  rig_axis* a = &core->axis[axis];
  if (a->phase == RIG_AXIS_PROFILE && !a->profile.active) {
    if (a->corrections == 0) a->profile_end = core->now;
    a->phase = RIG_AXIS_SETTLING;
    a->settle_deadline = core->now + rig_ms_to_ticks(core, core->config.settle_timeout);
    a->in_window_since = 0;
    a->rest_since = 0;
  }
  return a->phase == RIG_AXIS_SETTLING && settle_axis(core, axis);
}

void rig_motion_poll(rig_core* core) {
  if (core->stop_mask != 0) track_stop(core);
  if (!core->move_active) return;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const rig_axis* a = &core->axis[axis];
    if ((core->move_mask & (1u << axis)) &&
        (a->phase == RIG_AXIS_PROFILE || a->phase == RIG_AXIS_SETTLING)) {
      rig_motion_supervise(core, axis);
      if (!core->move_active) return; /* a fault ended the move */
    }
  }
  if (rig_motion_lag_pending(core)) return; /* a following error is being classified */
  bool all_settled = true;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(core->move_mask & (1u << axis))) continue;
    if (rig_motion_axis_settle(core, axis)) {
      for (uint8_t next = (uint8_t)(axis + 1u); next < RIG_AXIS_COUNT; ++next) {
        rig_axis* n = &core->axis[next];
        if (n->queued) {
          const rig_axis_config* cfg = &core->config.axis[next];
          n->queued = 0;
          start_towards_target(core, next, cfg->max_speed, cfg->accel);
          break;
        }
      }
    }
    if (!core->move_active) return;
    if (core->axis[axis].phase != RIG_AXIS_SETTLED) all_settled = false;
  }
  if (!all_settled) return;
  core->move_active = 0;
  rig_event event;
  rig_event_prepare(core, &event, RIG_EVENT_SETTLED);
  event.axis_mask = core->move_mask;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(core->move_mask & (1u << axis))) continue;
    const rig_axis* a = &core->axis[axis];
    if (a->settle_time_us > event.settle_time_us) event.settle_time_us = a->settle_time_us;
    event.corrections = (uint8_t)(event.corrections + a->corrections);
  }
  core->settle_time_us = event.settle_time_us;
  core->settle_corrections = event.corrections;
  rig_event_push(core, &event);
  if (core->trigger_when_settled) rig_trigger_fire(core, event.settle_time_us, event.corrections);
}
