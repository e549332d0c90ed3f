/* The parameter table: configuration fields and the named parameters that map onto them. */
#include "goniocal/protocol/params.h"

#include "goniocal/protocol/messages.h"

const gp_config_field gp_config_fields[] = {
#define GP_AXIS_FIELD_ROW(id, name, unit, lo, hi, dflt, summary) {id, 1, #name, unit, lo, hi, dflt, summary},
#define GP_GLOBAL_FIELD_ROW(id, name, unit, lo, hi, dflt, summary) {id, 0, #name, unit, lo, hi, dflt, summary},
    GP_CONFIG_AXIS_FIELDS(GP_AXIS_FIELD_ROW) GP_CONFIG_GLOBAL_FIELDS(GP_GLOBAL_FIELD_ROW)
#undef GP_AXIS_FIELD_ROW
#undef GP_GLOBAL_FIELD_ROW
    {0, 0, NULL, NULL, 0, 0, 0, NULL}};
const size_t gp_config_field_count = sizeof gp_config_fields / sizeof gp_config_fields[0] - 1u;

const gp_param gp_params[] = {
    {GP_PARAM_SETTLE_WINDOW_COUNTS, "settle_window_counts", GP_CONFIG_SETTLE_WINDOW, 0, 1, GP_SCALE_NONE, "counts"},
    {GP_PARAM_SETTLE_TIME_MS, "settle_time_ms", GP_CONFIG_SETTLE_DWELL, 0, 0, GP_SCALE_NONE, "ms"},
    {GP_PARAM_SETTLE_TIMEOUT_MS, "settle_timeout_ms", GP_CONFIG_SETTLE_TIMEOUT, 0, 0, GP_SCALE_NONE, "ms"},
    {GP_PARAM_TRIGGER_PULSE_US, "trigger_pulse_us", GP_CONFIG_TRIGGER_WIDTH, 0, 0, GP_SCALE_NONE, "us"},
    {GP_PARAM_HEARTBEAT_TIMEOUT_MS, "heartbeat_timeout_ms", GP_CONFIG_HEARTBEAT_TIMEOUT, 0, 0, GP_SCALE_NONE, "ms"},
    {GP_PARAM_MAX_VELOCITY_CPS, "max_velocity_cps", GP_CONFIG_MAX_SPEED, 1, 0, GP_SCALE_STEPS_AS_COUNTS, "counts/s"},
    {GP_PARAM_ACCELERATION_CPS2, "acceleration_cps2", GP_CONFIG_ACCEL, 1, 0, GP_SCALE_STEPS_AS_COUNTS, "counts/s^2"},
    {GP_PARAM_FOLLOWING_ERROR_COUNTS, "following_error_counts", GP_CONFIG_FOLLOWING_ERROR, 1, 0, GP_SCALE_NONE, "counts"},
    {GP_PARAM_SOFT_LIMIT_MIN, "soft_limit_min", GP_CONFIG_SOFT_LIMIT_MIN, 1, 0, GP_SCALE_NONE, "counts"},
    {GP_PARAM_SOFT_LIMIT_MAX, "soft_limit_max", GP_CONFIG_SOFT_LIMIT_MAX, 1, 0, GP_SCALE_NONE, "counts"},
};
const size_t gp_param_count = sizeof gp_params / sizeof gp_params[0];

const gp_config_field* gp_config_field_find(uint16_t id) {
  for (size_t i = 0; i < gp_config_field_count; ++i) {
    if (id != 0 && gp_config_fields[i].id == id) return &gp_config_fields[i];
  }
  return NULL;
}

int gp_param_resolve(uint16_t id, gp_param_target* target) {
  target->field = NULL;
  target->named = NULL;
  target->axis = 0;
  if (id & GP_PARAM_NATIVE) {
    const gp_config_field* field = gp_config_field_find((uint16_t)((id & 0x7fffu) >> 4));
    const uint8_t axis = (uint8_t)(id & 0xfu);
    if (field == NULL || axis >= (field->per_axis ? GP_AXIS_COUNT : 1u)) return 0;
    target->field = field;
    target->axis = axis;
    return 1;
  }
  for (size_t i = 0; i < gp_param_count; ++i) {
    const gp_param* p = &gp_params[i];
    const unsigned axes = p->per_axis ? GP_AXIS_COUNT : 1u;
    if (id >= p->id && id < p->id + axes) {
      target->field = gp_config_field_find(p->field);
      target->named = p;
      target->axis = (uint8_t)(id - p->id);
      return target->field != NULL;
    }
  }
  return 0;
}
