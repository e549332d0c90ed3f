/* The rig controller's configuration: every field, its unit, its limits and its default.
 *
 * The host reads and writes fields one at a time by (field id, axis) with an int32 value; each
 * set is validated against the field's own range AND against the fields it depends on (e.g. a
 * soft limit min must stay below max, a speed must be reachable with the step tick), so the
 * configuration is consistent after every successful set and unchanged after a refused one.
 * Defaults suit a 1-arcsec table: encoder 2^23 counts/rev, stepper 200 full steps x 64
 * microsteps x 180:1 gear = 2'304'000 microsteps/rev (1 arcsec = 6.47 counts = 1.78 steps).
 *
 * Field ids are part of the wire protocol (protocol/SPEC.md, CONFIG_GET / CONFIG_SET): never
 * renumber, only append.
 */
#ifndef GONIOCAL_RIG_CONFIG_H
#define GONIOCAL_RIG_CONFIG_H

#include <stdint.h>

#include "port/port.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per-axis fields (axis = 0 psi, 1 phi). */
#define RIG_CONFIG_AXIS_FIELDS(X)                                                            \
  /*  id  name                  unit          min        max          default */            \
  X(1, COUNTS_PER_REV, "counts", 4096, 1073741824, 8388608)                                \
  X(2, STEPS_PER_REV, "steps", 200, 1073741824, 2304000)                                   \
  X(3, MAX_SPEED, "steps/s", 1, 1000000, 48000) /* <= step_tick_hz/2; 7.5 deg/s */         \
  X(4, ACCEL, "steps/s^2", 10, 10000000, 96000) /* 15 deg/s^2 */                           \
  X(5, SOFT_LIMIT_MIN, "counts", -1073741824, 1073741824, -2097152) /* -90 deg */       \
  X(6, SOFT_LIMIT_MAX, "counts", -1073741824, 1073741824, 2097152) /* +90 deg */         \
  X(7, HOME_DIRECTION, "sign", -1, 1, 1) /* -1 or +1: first search direction */            \
  X(8, HOME_SPEED, "steps/s", 1, 1000000, 32000) /* search; final approach is 1/8 */       \
  X(9, SETTLE_WINDOW, "counts", 1, 1000000, 3) /* |encoder - target| <= window */          \
  X(10, FOLLOWING_ERROR, "counts", 10, 100000000, 2000)  /* |encoder - commanded| */       \
  X(11, STALL_TIME, "ms", 10, 60000, 200) /* no encoder motion while stepping */

/* Fields of the whole controller (axis must be 0). */
#define RIG_CONFIG_GLOBAL_FIELDS(X)                                                          \
  X(32, SETTLE_DWELL, "ms", 0, 60000, 50) /* inside the window this long */               \
  X(33, SETTLE_VELOCITY, "counts/s", 0, 1000000, 200) /* and slower than this */            \
  X(34, SETTLE_TIMEOUT, "ms", 10, 600000, 5000) /* not settled by then: fault */            \
  X(35, CORRECTION_TRIES, "tries", 0, 20, 4) /* closed-loop corrections per move */         \
  X(36, TRIGGER_DELAY, "us", 0, 1000000, 100) /* settle -> trigger rising edge */           \
  X(37, TRIGGER_WIDTH, "us", 1, 1000000, 1000)                                              \
  X(38, EXPOSURE_TIMEOUT, "ms", 0, 60000, 200) /* 0: do not require confirmation */         \
  X(39, HEARTBEAT_TIMEOUT, "ms", 0, 600000, 0) /* 0: off; else stop and hold */             \
  X(40, LIMIT_DEBOUNCE, "us", 0, 100000, 200) /* input active this long = tripped */        \
  X(41, MOVE_MODE, "enum", 0, 1, 0) /* 0 coordinated, 1 sequential (psi then phi) */        \
  X(42, TRIGGER_ON_SETTLE, "bool", 0, 1, 0) /* fire a trigger when a move settles */

typedef enum rig_config_field {
#define RIG_CONFIG_ENUM(id, name, unit, lo, hi, dflt) RIG_CONFIG_##name = (id),
  RIG_CONFIG_AXIS_FIELDS(RIG_CONFIG_ENUM) RIG_CONFIG_GLOBAL_FIELDS(RIG_CONFIG_ENUM)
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

/* Static description of a field, for the host's table and for error messages. */
typedef struct rig_config_field_info {
  uint16_t id;
  uint8_t per_axis; /* 1: one value per axis */
  const char* name; /* e.g. "MAX_SPEED" */
  const char* unit;
  int32_t min, max, default_value;
} rig_config_field_info;

/* The table of fields (NULL-terminated by a zero id); and the lookup by id (NULL if none). */
const rig_config_field_info* rig_config_fields(void);
const rig_config_field_info* rig_config_field_find(uint16_t id);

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
