/* The rig controller's core as a typed API: motion, homing, settle, trigger, alarms, status.
 *
 * This is the layer below the wire protocol. rig/firmware.h wraps one rig_core instance plus
 * the protocol link endpoint for a port; unit tests drive rig_core instances directly (several
 * may live in one process: no globals). All positions are encoder counts relative to the
 * axis' index (after homing; relative to the count at boot before), all times port ticks.
 *
 * Context rules: rig_core_step_tick, rig_core_index, rig_core_trigger_edge,
 * rig_core_exposure_edge and rig_core_safety_input are [ISR]; everything else is [MAIN].
 */
#ifndef GONIOCAL_RIG_CORE_H
#define GONIOCAL_RIG_CORE_H

#include <stdbool.h>
#include <stdint.h>

#include "port/port.h"
#include "rig/config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Results of commands (mapped 1:1 onto the protocol's error codes by the dispatcher). */
typedef enum rig_result {
  RIG_OK = 0,
  RIG_ERR_BUSY = 1,             /* a move, homing or trigger is in progress */
  RIG_ERR_NOT_HOMED = 2,        /* a move of an axis whose position is unknown */
  RIG_ERR_FAULTED = 3,          /* the alarm is latched: clear it first */
  RIG_ERR_OUT_OF_RANGE = 4,     /* target outside the soft limits */
  RIG_ERR_BAD_ARGUMENT = 5,     /* empty axis mask, unknown axis, ... */
  RIG_ERR_CONDITION_ACTIVE = 6, /* clear refused: E-stop or driver fault still active */
  RIG_ERR_UNSUPPORTED = 7       /* the port cannot do it (e.g. bootloader in the sim) */
} rig_result;

/* Cause of the latched alarm. Values are part of the wire protocol: only append. */
typedef enum rig_fault {
  RIG_FAULT_NONE = 0,
  RIG_FAULT_LIMIT = 1,           /* a limit switch in the direction of travel */
  RIG_FAULT_ESTOP = 2,
  RIG_FAULT_DRIVER = 3,          /* driver-fault input */
  RIG_FAULT_FOLLOWING_ERROR = 4, /* |encoder - commanded| > FOLLOWING_ERROR while moving */
  RIG_FAULT_STALL = 5,           /* steps issued, encoder did not move (stall or dropout) */
  RIG_FAULT_EXPOSURE = 6,        /* trigger sent, exposure-active never seen in time */
  RIG_FAULT_HEARTBEAT = 7,       /* no frame from the host for HEARTBEAT_TIMEOUT */
  RIG_FAULT_WATCHDOG_RESET = 8,  /* the MCU came up from a watchdog reset */
  RIG_FAULT_HOMING = 9,          /* no index pulse between the limits */
  RIG_FAULT_NOT_SETTLED = 10,    /* no settle within SETTLE_TIMEOUT / CORRECTION_TRIES */
  RIG_FAULT_TRIGGER_LOST = 11    /* the port never reported the trigger edge */
} rig_fault;
#define RIG_FAULT_COUNT 12

/* Overall state, in priority order (a fault hides everything else). */
typedef enum rig_state {
  RIG_STATE_IDLE = 0,
  RIG_STATE_HOMING = 1,
  RIG_STATE_MOVING = 2,     /* a profile is running */
  RIG_STATE_SETTLING = 3,   /* profiles done, waiting for the encoders (with corrections) */
  RIG_STATE_TRIGGERING = 4, /* trigger pulse / exposure confirmation pending */
  RIG_STATE_FAULT = 5
} rig_state;

typedef enum rig_event_type {
  RIG_EVENT_SETTLED = 1,   /* a move ended inside the settle window */
  RIG_EVENT_TRIGGERED = 2, /* a trigger pulse went out and the exposure was confirmed */
  RIG_EVENT_FAULT = 3,     /* the alarm latched */
  RIG_EVENT_HOMED = 4      /* homing of the axis in axis_mask finished (one event per axis) */
} rig_event_type;

typedef struct rig_event {
  uint8_t type;      /* rig_event_type */
  uint8_t axis_mask; /* SETTLED/HOMED: axes concerned; FAULT: bit of the faulting axis (0 = none) */
  uint8_t fault;     /* FAULT: rig_fault */
  uint8_t corrections;       /* SETTLED/TRIGGERED: closed-loop corrections used */
  uint32_t trigger_count;    /* TRIGGERED: 1 for the first trigger after boot */
  int32_t position[RIG_AXIS_COUNT];  /* encoder counts: latched at the edge for TRIGGERED */
  int32_t commanded[RIG_AXIS_COUNT]; /* commanded counts (from the step positions) */
  uint32_t settle_time_us;   /* SETTLED/TRIGGERED: profile end -> settled */
  uint64_t timestamp;        /* ticks since boot: the trigger edge for TRIGGERED */
  int32_t index_position;    /* HOMED: the index in the counts used before this homing */
} rig_event;

typedef struct rig_axis_status {
  int32_t target;    /* last requested target, counts */
  int32_t commanded; /* step position converted to counts */
  int32_t encoder;   /* encoder counts */
  int32_t step_position;
  uint8_t homed, moving, settled;
} rig_axis_status;

typedef struct rig_status {
  uint8_t state;       /* rig_state */
  uint8_t fault;       /* rig_fault latched (NONE if clear) */
  uint8_t fault_axis;  /* 0xff when the fault concerns no axis */
  uint8_t reset_cause; /* rig_reset_cause at boot */
  uint32_t inputs;     /* RIG_INPUT_* levels now */
  uint32_t trigger_count;
  uint64_t uptime;     /* ticks since boot */
  rig_axis_status axis[RIG_AXIS_COUNT];
} rig_status;

typedef struct rig_move_request {
  uint8_t axis_mask;                  /* bit i: move axis i */
  uint8_t relative;                   /* 1: counts are offsets from the current target */
  uint8_t trigger_when_settled;       /* 1: fire a trigger once the move has settled */
  int32_t counts[RIG_AXIS_COUNT];
} rig_move_request;

/* ---------------------------------------------------------------------------------------- */
/* The state. Fields are private to firmware/core; they are here only so a caller can hold an
 * instance in static storage. `volatile` marks what the ISR hooks write. */

#define RIG_EVENT_QUEUE 16u

typedef enum rig_axis_phase {
  RIG_AXIS_IDLE = 0,
  RIG_AXIS_PROFILE,  /* steps being issued */
  RIG_AXIS_SETTLING, /* waiting for the encoder */
  RIG_AXIS_SETTLED
} rig_axis_phase;

typedef enum rig_home_phase {
  RIG_HOME_NONE = 0,
  RIG_HOME_SEARCH,   /* jog in home direction until an index (or a limit: reverse once) */
  RIG_HOME_STOPPING, /* decelerating after the first index */
  RIG_HOME_BACKOFF,  /* move back past the index */
  RIG_HOME_APPROACH, /* slow final approach in the home direction; capture the index */
  RIG_HOME_FINISH,   /* decelerate, then define zero */
  RIG_HOME_CENTER    /* move to zero and settle there */
} rig_home_phase;

typedef struct rig_profile { /* owned by the step tick once `active` is set */
  volatile int32_t position;     /* microsteps */
  volatile int32_t target;
  volatile uint8_t active;       /* profile running */
  volatile uint8_t stop_request; /* decelerate to a stop as soon as possible */
  volatile uint8_t halted;       /* frozen by a safety input (RIG_INPUT_* bit in halt_input) */
  volatile uint32_t halt_input;
  uint32_t velocity;             /* Q32 steps per tick */
  uint32_t max_velocity, min_velocity, accel; /* Q32 steps per tick, per tick */
  uint32_t phase;                /* Q32 fraction of a step */
  int32_t accel_steps;           /* steps taken while accelerating = braking distance */
  int8_t direction;              /* +1/-1 of the DIR output */
  uint16_t debounce;             /* consecutive ticks a stopping input was active */
} rig_profile;

typedef struct rig_axis {
  rig_profile profile;
  volatile uint8_t index_seen;
  volatile int32_t index_count; /* raw encoder count at the last index */
  int32_t encoder_zero;         /* raw count that is position 0 */
  int32_t target;               /* counts */
  uint8_t homed;
  uint8_t phase;                /* rig_axis_phase */
  uint8_t home_phase;           /* rig_home_phase */
  uint8_t home_reversed;
  uint8_t corrections;
  uint8_t queued;               /* sequential mode: waits for the previous axis */
  int8_t home_direction;        /* current search direction */
  int32_t home_backoff;         /* steps moved back past the index */
  int32_t home_index_position;  /* the index found, in the counts before the new zero */
  uint64_t profile_end;         /* tick the profile ended (settle time origin) */
  uint64_t in_window_since;     /* 0: not in the settle window */
  uint64_t rest_since;          /* 0: not at rest; else the encoder's spread since then is */
  int32_t rest_min, rest_max;   /* within SETTLE_WINDOW: the oscillation has died down */
  uint64_t settle_deadline;
  uint32_t settle_time_us;
  /* velocity estimate and stall window, sampled by poll */
  int32_t last_encoder;
  uint64_t last_sample;
  int32_t velocity;             /* counts/s */
  int32_t stall_encoder, stall_steps;
  uint64_t stall_since;
  /* a following error being classified: stall (encoder stood still) or lag */
  uint8_t lag_pending;
  uint64_t lag_since;
  int32_t lag_encoder, lag_steps;
} rig_axis;

typedef enum rig_trigger_phase {
  RIG_TRIGGER_IDLE = 0,
  RIG_TRIGGER_WAIT_EDGE,
  RIG_TRIGGER_WAIT_EXPOSURE
} rig_trigger_phase;

typedef struct rig_trigger {
  uint8_t phase;
  volatile uint8_t edge_seen;
  volatile uint8_t exposure_seen;
  volatile uint32_t edge_tick;
  volatile int32_t edge_count[RIG_AXIS_COUNT];
  uint64_t edge_time;  /* extended edge tick */
  uint64_t deadline;
  uint32_t count;
  uint32_t settle_time_us;
  uint8_t corrections;
} rig_trigger;

typedef struct rig_core {
  const rig_port* port;
  rig_config config;
  rig_axis axis[RIG_AXIS_COUNT];
  rig_trigger trigger;
  uint8_t homing_mask;  /* axes still to home, in order psi then phi */
  uint8_t move_active;  /* a move (one or both axes) is in progress */
  uint8_t move_mask;
  uint8_t stop_mask;    /* axes braking after STOP: their target is set where they stop */
  uint8_t fault;        /* rig_fault */
  uint8_t fault_axis;
  uint8_t reset_cause;
  uint8_t trigger_when_settled; /* of the move in progress (or TRIGGER_ON_SETTLE) */
  uint64_t last_host_frame;
  uint64_t now;         /* extended ticks */
  uint32_t last_tick;
  uint32_t ticks_per_ms;
  uint16_t debounce_ticks; /* LIMIT_DEBOUNCE in step ticks */
  uint8_t settle_corrections; /* of the last settled move */
  uint32_t settle_time_us;    /* of the last settled move */
  rig_event events[RIG_EVENT_QUEUE];
  uint8_t event_head, event_count;
  uint32_t events_dropped;
} rig_core;

/* ---- lifecycle -------------------------------------------------------------------------- */
void rig_core_init(rig_core* core, const rig_port* port);
/* [MAIN] Advance every state machine; `now` is port->ticks_now(). */
void rig_core_poll(rig_core* core, uint32_t now);

/* ---- ISR hooks (see rig/firmware.h for their meaning) ----------------------------------- */
void rig_core_step_tick(rig_core* core);
void rig_core_index(rig_core* core, uint8_t axis, int32_t count_at_index);
void rig_core_trigger_edge(rig_core* core, uint32_t tick, int32_t count_psi, int32_t count_phi);
void rig_core_exposure_edge(rig_core* core, uint32_t tick, bool active);
void rig_core_safety_input(rig_core* core);

/* ---- commands --------------------------------------------------------------------------- */
rig_result rig_core_home(rig_core* core, uint8_t axis_mask);
rig_result rig_core_move(rig_core* core, const rig_move_request* request);
/* Decelerate every axis to a stop (no fault); the targets become the stopped positions. */
rig_result rig_core_stop(rig_core* core);
/* Fire one trigger now (the axes need not be settled; settle_time_us is then 0). */
rig_result rig_core_trigger(rig_core* core);
/* Leaves FAULT once E-stop and driver-fault inputs are inactive and every axis has stopped.
 * The step positions are re-derived from the encoders. The homed flags survive faults that
 * cannot have moved the table behind the encoder's back (limit, heartbeat, exposure, settle,
 * trigger); after E-stop, driver fault, stall, following error or a watchdog reset the axes
 * must be homed again. */
rig_result rig_core_clear_fault(rig_core* core);
/* True while a move, homing or trigger is in progress (or an axis still brakes). */
bool rig_core_busy(const rig_core* core);
/* Any valid frame from the host: feeds the heartbeat watch (HEARTBEAT_TIMEOUT applies only
 * while an axis moves or homes: an idle rig may be left alone by the host). */
void rig_core_host_alive(rig_core* core);
rig_config_status rig_core_config_set(rig_core* core, uint16_t field, uint8_t axis,
                                      int32_t value, const char** why);
rig_config_status rig_core_config_get(const rig_core* core, uint16_t field, uint8_t axis,
                                      int32_t* value);
void rig_core_status(const rig_core* core, rig_status* status);
/* Pop the oldest pending event; false if none. */
bool rig_core_next_event(rig_core* core, rig_event* event);
/* Latch a fault from outside the core's own checks (e.g. the link layer). */
void rig_core_raise_fault(rig_core* core, rig_fault fault, uint8_t axis);

const char* rig_fault_name(rig_fault fault);

#ifdef __cplusplus
}
#endif

#endif /* GONIOCAL_RIG_CORE_H */
