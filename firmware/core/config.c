/* Configuration: defaults, per-field range checks (the protocol's field table) and the
 * cross-field rules. */
#include "rig/config.h"

#include <stddef.h>

/* Where a field lives in the struct; NULL for an unknown id. The axis was checked. */
static int32_t* field_slot(rig_config* config, uint16_t id, uint8_t axis) {
  rig_axis_config* a = &config->axis[axis];
  switch ((rig_config_field)id) {
    case RIG_CONFIG_COUNTS_PER_REV: return &a->counts_per_rev;
    case RIG_CONFIG_STEPS_PER_REV: return &a->steps_per_rev;
    case RIG_CONFIG_MAX_SPEED: return &a->max_speed;
    case RIG_CONFIG_ACCEL: return &a->accel;
    case RIG_CONFIG_SOFT_LIMIT_MIN: return &a->soft_limit_min;
    case RIG_CONFIG_SOFT_LIMIT_MAX: return &a->soft_limit_max;
    case RIG_CONFIG_HOME_DIRECTION: return &a->home_direction;
    case RIG_CONFIG_HOME_SPEED: return &a->home_speed;
    case RIG_CONFIG_SETTLE_WINDOW: return &a->settle_window;
    case RIG_CONFIG_FOLLOWING_ERROR: return &a->following_error;
    case RIG_CONFIG_STALL_TIME: return &a->stall_time;
    case RIG_CONFIG_SETTLE_DWELL: return &config->settle_dwell;
    case RIG_CONFIG_SETTLE_VELOCITY: return &config->settle_velocity;
    case RIG_CONFIG_SETTLE_TIMEOUT: return &config->settle_timeout;
    case RIG_CONFIG_CORRECTION_TRIES: return &config->correction_tries;
    case RIG_CONFIG_TRIGGER_DELAY: return &config->trigger_delay;
    case RIG_CONFIG_TRIGGER_WIDTH: return &config->trigger_width;
    case RIG_CONFIG_EXPOSURE_TIMEOUT: return &config->exposure_timeout;
    case RIG_CONFIG_HEARTBEAT_TIMEOUT: return &config->heartbeat_timeout;
    case RIG_CONFIG_LIMIT_DEBOUNCE: return &config->limit_debounce;
    case RIG_CONFIG_MOVE_MODE: return &config->move_mode;
    case RIG_CONFIG_TRIGGER_ON_SETTLE: return &config->trigger_on_settle;
  }
  return NULL;
}

static rig_config_status locate(const rig_config* config, uint16_t id, uint8_t axis,
                                const rig_config_field_info** info, int32_t** slot) {
  *info = gp_config_field_find(id);
  if (*info == NULL) return RIG_CONFIG_UNKNOWN_FIELD;
  if (axis >= RIG_AXIS_COUNT || (!(*info)->per_axis && axis != 0)) return RIG_CONFIG_BAD_AXIS;
  /* The cast drops const only to share one lookup between get and set. */
  *slot = field_slot((rig_config*)config, id, axis);
  return *slot != NULL ? RIG_CONFIG_OK : RIG_CONFIG_UNKNOWN_FIELD;
}

void rig_config_defaults(rig_config* config) {
  for (const rig_config_field_info* f = gp_config_fields; f->id != 0; ++f) {
    const uint8_t axes = (uint8_t)(f->per_axis ? RIG_AXIS_COUNT : 1u);
    for (uint8_t axis = 0; axis < axes; ++axis) {
      *field_slot(config, f->id, axis) = f->default_value;
    }
  }
}

rig_config_status rig_config_get(const rig_config* config, uint16_t id, uint8_t axis,
                                 int32_t* value) {
  const rig_config_field_info* info;
  int32_t* slot;
  rig_config_status status = locate(config, id, axis, &info, &slot);
  if (status == RIG_CONFIG_OK) *value = *slot;
  return status;
}

static rig_config_status fail(const char** why, const char* message) {
  if (why != NULL) *why = message;
  return RIG_CONFIG_INCONSISTENT;
}

rig_config_status rig_config_validate(const rig_config* config, uint32_t step_tick_hz,
                                      const char** why) {
  for (const rig_config_field_info* f = gp_config_fields; f->id != 0; ++f) {
    const uint8_t axes = (uint8_t)(f->per_axis ? RIG_AXIS_COUNT : 1u);
    for (uint8_t axis = 0; axis < axes; ++axis) {
      int32_t value = *field_slot((rig_config*)config, f->id, axis);
      if (value < f->min || value > f->max) {
        if (why != NULL) *why = f->name;
        return RIG_CONFIG_OUT_OF_RANGE;
      }
    }
  }
  const int64_t max_step_rate = (int64_t)step_tick_hz / 2;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const rig_axis_config* a = &config->axis[axis];
    if (a->max_speed > max_step_rate) {
      return fail(why, "MAX_SPEED exceeds half the step tick rate");
    }
    if (a->home_speed > a->max_speed) return fail(why, "HOME_SPEED exceeds MAX_SPEED");
    if (a->home_direction == 0) return fail(why, "HOME_DIRECTION must be -1 or +1");
    if (a->soft_limit_min >= a->soft_limit_max) {
      return fail(why, "SOFT_LIMIT_MIN must be below SOFT_LIMIT_MAX");
    }
    /* One revolution of travel at most: the index is then met once between the limits. */
    if ((int64_t)a->soft_limit_max - a->soft_limit_min > (int64_t)a->counts_per_rev) {
      return fail(why, "soft limits span more than COUNTS_PER_REV");
    }
    /* The settle window must be reachable by whole microsteps: at least one step wide. */
    if ((int64_t)a->settle_window * 2 * a->steps_per_rev < (int64_t)a->counts_per_rev) {
      return fail(why, "SETTLE_WINDOW is narrower than one microstep (2*window < counts/step)");
    }
    if (a->following_error <= a->settle_window) {
      return fail(why, "FOLLOWING_ERROR must exceed SETTLE_WINDOW");
    }
  }
  if (config->settle_timeout <= config->settle_dwell) {
    return fail(why, "SETTLE_TIMEOUT must exceed SETTLE_DWELL");
  }
  if (config->heartbeat_timeout != 0 && config->heartbeat_timeout < 50) {
    return fail(why, "HEARTBEAT_TIMEOUT must be 0 (off) or at least 50 ms");
  }
  return RIG_CONFIG_OK;
}

rig_config_status rig_config_set(rig_config* config, uint16_t id, uint8_t axis, int32_t value,
                                 uint32_t step_tick_hz, const char** why) {
  const rig_config_field_info* info;
  int32_t* slot;
  rig_config_status status = locate(config, id, axis, &info, &slot);
  if (status != RIG_CONFIG_OK) return status;
  if (value < info->min || value > info->max) {
    if (why != NULL) *why = info->name;
    return RIG_CONFIG_OUT_OF_RANGE;
  }
  const int32_t previous = *slot;
  *slot = value;
  status = rig_config_validate(config, step_tick_hz, why);
  if (status != RIG_CONFIG_OK) *slot = previous;
  return status;
}
