/* The rig controller's configuration: every field, its unit, its limits and its default.
 *
 * The host reads and writes fields one at a time by (field id, axis) with an int32 value; each
 * set is validated against the field's own range AND against the fields it depends on (e.g. a
 * soft limit min must stay below max, a speed must be reachable with the step tick), so the
 * configuration is consistent after every successful set and unchanged after a refused one.
 * Defaults suit a 1-arcsec table: encoder 2^23 counts/rev, stepper 200 full steps x 64
 * microsteps x 180:1 gear = 2'304'000 microsteps/rev (1 arcsec = 6.47 counts = 1.78 steps).
 *
 * Field ids are part of the wire protocol (protocol/SPEC.md 6.4, CONFIG_GET / CONFIG_SET): the
 * table lives in protocol/ (goniocal/protocol/params.h).
 */
#ifndef GONIOCAL_RIG_CONFIG_H
#define GONIOCAL_RIG_CONFIG_H

#include <stdint.h>

#include "goniocal/protocol/params.h"
#include "port/port.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The fields, their units, ranges and defaults are the protocol's parameter table
 * (goniocal/protocol/params.h: GP_CONFIG_AXIS_FIELDS, GP_CONFIG_GLOBAL_FIELDS). */
typedef enum rig_config_field {
#define RIG_CONFIG_ENUM(id, name, unit, lo, hi, dflt, summary) RIG_CONFIG_##name = (id),
  GP_CONFIG_AXIS_FIELDS(RIG_CONFIG_ENUM) GP_CONFIG_GLOBAL_FIELDS(RIG_CONFIG_ENUM)
#undef RIG_CONFIG_ENUM
} rig_config_field;

typedef struct rig_axis_config {
  int32_t counts_per_rev;
  int32_t steps_per_rev;
  int32_t max_speed;
  int32_t accel;
  int32_t soft_limit_min;
  int32_t soft_limit_max;
  int32_t home_direction;
  int32_t home_speed;
  int32_t settle_window;
  int32_t following_error;
  int32_t stall_time;
} rig_axis_config;

typedef struct rig_config {
  rig_axis_config axis[RIG_AXIS_COUNT];
  int32_t settle_dwell;
  int32_t settle_velocity;
  int32_t settle_timeout;
  int32_t correction_tries;
  int32_t trigger_delay;
  int32_t trigger_width;
  int32_t exposure_timeout;
  int32_t heartbeat_timeout;
  int32_t limit_debounce;
  int32_t move_mode;
  int32_t trigger_on_settle;
} rig_config;

/* Outcome of a get/set: which check failed. */
typedef enum rig_config_status {
  RIG_CONFIG_OK = 0,
  RIG_CONFIG_UNKNOWN_FIELD = 1,  /* no such field id */
  RIG_CONFIG_BAD_AXIS = 2,       /* axis >= RIG_AXIS_COUNT, or != 0 for a global field */
  RIG_CONFIG_OUT_OF_RANGE = 3,   /* value outside the field's [min, max] */
  RIG_CONFIG_INCONSISTENT = 4,   /* in range, but contradicts another field (see message) */
  RIG_CONFIG_BUSY = 5            /* motion fields cannot change while an axis moves/homes */
} rig_config_status;

/* Static description of a field (the protocol's table row). */
typedef gp_config_field rig_config_field_info;

void rig_config_defaults(rig_config* config);
rig_config_status rig_config_get(const rig_config* config, uint16_t id, uint8_t axis,
                                 int32_t* value);
/* Validates and stores; on failure the config is unchanged and `why` (if not NULL) points to
 * a static sentence naming the broken rule. `step_tick_hz` bounds the speeds. */
rig_config_status rig_config_set(rig_config* config, uint16_t id, uint8_t axis, int32_t value,
                                 uint32_t step_tick_hz, const char** why);
/* Full consistency check of a whole config (used by set and by tests). */
rig_config_status rig_config_validate(const rig_config* config, uint32_t step_tick_hz,
                                      const char** why);

#ifdef __cplusplus
}
#endif

#endif /* GONIOCAL_RIG_CONFIG_H */
