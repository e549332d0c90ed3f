/* goniocal wire protocol: the parameter table of CONFIG_GET / CONFIG_SET (SPEC.md 6.4).
 *
 * Two ways to address a parameter, both i32 values behind a u16 id:
 *   - the configuration fields themselves ("native" ids): 0x8000 | field << 4 | axis, one per
 *     field of GP_CONFIG_AXIS_FIELDS (axis 0 or 1) and GP_CONFIG_GLOBAL_FIELDS (axis 0);
 *   - the named parameters 0x0001.. (gp_params): each is one field in other units or for both
 *     axes at once (e.g. 0x0100 + axis, maximum velocity in counts/s, is MAX_SPEED in steps/s).
 * The firmware keeps its configuration in these fields with these ranges and defaults; the host
 * names them from the same table, and SPEC.md's parameter tables are printed from it
 * (protocol/tools/print_spec_tables.c), so the three cannot disagree.
 * Field ids and parameter ids are part of the wire protocol: never renumber, only append. */
#ifndef GONIOCAL_PROTOCOL_PARAMS_H
#define GONIOCAL_PROTOCOL_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Per-axis configuration fields (axis 0 psi, 1 phi).
 *  X(id, NAME, unit, min, max, default, summary) */
#define GP_CONFIG_AXIS_FIELDS(X)                                                                          \
  X(1, COUNTS_PER_REV, "counts", 4096, 1073741824, 8388608, "encoder counts per revolution")           \
  X(2, STEPS_PER_REV, "steps", 200, 1073741824, 2304000, "motor microsteps per table revolution")     \
  X(3, MAX_SPEED, "steps/s", 1, 1000000, 48000, "top speed (at most half the step tick rate)")        \
  X(4, ACCEL, "steps/s^2", 10, 10000000, 96000, "acceleration and deceleration")                      \
  X(5, SOFT_LIMIT_MIN, "counts", -1073741824, 1073741824, -2097152, "lowest target (inclusive)")      \
  X(6, SOFT_LIMIT_MAX, "counts", -1073741824, 1073741824, 2097152, "highest target (inclusive)")      \
  X(7, HOME_DIRECTION, "sign", -1, 1, 1, "first homing search direction: -1 or +1")                   \
  X(8, HOME_SPEED, "steps/s", 1, 1000000, 32000, "homing search speed; the final approach is 1/8")   \
  X(9, SETTLE_WINDOW, "counts", 1, 1000000, 3, "settled when abs(encoder - target) <= window")        \
  X(10, FOLLOWING_ERROR, "counts", 10, 100000000, 2000, "fault when abs(encoder - commanded) exceeds") \
  X(11, STALL_TIME, "ms", 10, 60000, 200, "stall fault when the encoder does not follow this long")

/* Fields of the whole controller (axis 0 only). */
#define GP_CONFIG_GLOBAL_FIELDS(X)                                                                        \
  X(32, SETTLE_DWELL, "ms", 0, 60000, 50, "time inside the settle window before SETTLED")             \
  X(33, SETTLE_VELOCITY, "counts/s", 0, 1000000, 200, "and no faster than this")                      \
  X(34, SETTLE_TIMEOUT, "ms", 10, 600000, 5000, "not settled by then: settle timeout fault")          \
  X(35, CORRECTION_TRIES, "tries", 0, 20, 4, "closed-loop corrections per move")                      \
  X(36, TRIGGER_DELAY, "us", 0, 1000000, 100, "settled to the trigger's rising edge")                 \
  X(37, TRIGGER_WIDTH, "us", 1, 1000000, 1000, "camera trigger pulse width")                          \
  X(38, EXPOSURE_TIMEOUT, "ms", 0, 60000, 200, "edge to exposure-active; 0: not required")            \
  X(39, HEARTBEAT_TIMEOUT, "ms", 0, 600000, 0, "0 off, else at least 50: host silent this long while moving: fault") \
  X(40, LIMIT_DEBOUNCE, "us", 0, 100000, 200, "a limit input active this long has tripped")           \
  X(41, MOVE_MODE, "enum", 0, 1, 0, "0 coordinated, 1 sequential (psi then phi)")                     \
  X(42, TRIGGER_ON_SETTLE, "bool", 0, 1, 0, "fire a trigger whenever a move settles")

typedef enum gp_config_field_id {
#define GP_CONFIG_FIELD_ENUM(id, name, unit, lo, hi, dflt, summary) GP_CONFIG_##name = (id),
  GP_CONFIG_AXIS_FIELDS(GP_CONFIG_FIELD_ENUM) GP_CONFIG_GLOBAL_FIELDS(GP_CONFIG_FIELD_ENUM)
#undef GP_CONFIG_FIELD_ENUM
} gp_config_field_id;

/* One configuration field: its id, whether it has one value per axis, unit, range, default. */
typedef struct gp_config_field {
  uint16_t id;
  uint8_t per_axis; /* 1: one value per axis */
  const char* name; /* e.g. "MAX_SPEED" */
  const char* unit;
  int32_t min, max, default_value;
  const char* summary;
} gp_config_field;

/* Every field, terminated by a row with id 0 (gp_config_field_count excludes it). */
extern const gp_config_field gp_config_fields[];
extern const size_t gp_config_field_count;
const gp_config_field* gp_config_field_find(uint16_t id); /* NULL when unknown */

/* Native parameter ids: 0x8000 | field << 4 | axis. */
#define GP_PARAM_NATIVE 0x8000u
#define GP_PARAM_NATIVE_ID(field, axis) ((uint16_t)(GP_PARAM_NATIVE | ((unsigned)(field) << 4) | (axis)))

/* Named parameter ids (per-axis ones add the axis). */
typedef enum gp_param_id {
  GP_PARAM_SETTLE_WINDOW_COUNTS = 0x0001,   /* SETTLE_WINDOW of both axes */
  GP_PARAM_SETTLE_TIME_MS = 0x0002,         /* SETTLE_DWELL */
  GP_PARAM_SETTLE_TIMEOUT_MS = 0x0003,      /* SETTLE_TIMEOUT */
  GP_PARAM_TRIGGER_PULSE_US = 0x0004,       /* TRIGGER_WIDTH */
  GP_PARAM_HEARTBEAT_TIMEOUT_MS = 0x0005,   /* HEARTBEAT_TIMEOUT */
  GP_PARAM_MAX_VELOCITY_CPS = 0x0100,       /* + axis: MAX_SPEED in counts/s */
  GP_PARAM_ACCELERATION_CPS2 = 0x0110,      /* + axis: ACCEL in counts/s^2 */
  GP_PARAM_FOLLOWING_ERROR_COUNTS = 0x0120, /* + axis: FOLLOWING_ERROR */
  GP_PARAM_SOFT_LIMIT_MIN = 0x0130,         /* + axis: SOFT_LIMIT_MIN */
  GP_PARAM_SOFT_LIMIT_MAX = 0x0140          /* + axis: SOFT_LIMIT_MAX */
} gp_param_id;

/* How a named parameter's value relates to its field's. */
typedef enum gp_param_scale {
  GP_SCALE_NONE = 0,     /* the field's own value */
  GP_SCALE_STEPS_AS_COUNTS /* a rate in steps: the wire carries counts, value * counts_per_rev /
                            * steps_per_rev of the axis, rounded half away from zero */
} gp_param_scale;

typedef struct gp_param {
  uint16_t id;       /* first id; per-axis parameters add the axis */
  const char* name;  /* the host's name, e.g. "max_velocity_cps" */
  uint16_t field;    /* gp_config_field_id it reads and writes */
  uint8_t per_axis;  /* 1: id + axis */
  uint8_t both_axes; /* 1: a per-axis field shown as one value: CONFIG_SET writes every axis (all or
                      * none), CONFIG_GET reads axis 0 */
  uint8_t scale;     /* gp_param_scale */
  const char* unit;  /* of the wire value */
} gp_param;

extern const gp_param gp_params[];
extern const size_t gp_param_count;

/* What a parameter id addresses. */
typedef struct gp_param_target {
  const gp_config_field* field;
  const gp_param* named; /* NULL for a native id */
  uint8_t axis;          /* the axis addressed (0 for both_axes and global fields) */
} gp_param_target;

/* Resolves a CONFIG_GET/CONFIG_SET id; returns 0 when no parameter has that id (SPEC: bad value,
 * bad_field 1), including a native id of an unknown field or an axis the field does not have. */
int gp_param_resolve(uint16_t id, gp_param_target* target);

#ifdef __cplusplus
}
#endif

#endif
