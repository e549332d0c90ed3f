/* The core's lifecycle, its ISR entry points, status and the unit conversions. */
#include "core_internal.h"

#include <string.h>

static int64_t round_div(int64_t num, int64_t den) {
  return num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
}

int32_t rig_steps_from_counts(const rig_axis_config* axis, int64_t counts) {
  return (int32_t)round_div(counts * axis->steps_per_rev, axis->counts_per_rev);
}

int32_t rig_counts_from_steps(const rig_axis_config* axis, int64_t steps) {
  return (int32_t)round_div(steps * axis->counts_per_rev, axis->steps_per_rev);
}

int32_t rig_axis_encoder(const rig_core* core, uint8_t axis) {
  const uint32_t raw = (uint32_t)core->port->encoder_count(core->port->ctx, axis);
  return (int32_t)(raw - (uint32_t)core->axis[axis].encoder_zero);
}

uint64_t rig_ms_to_ticks(const rig_core* core, int32_t ms) {
  return (uint64_t)(ms < 0 ? 0 : ms) * core->ticks_per_ms;
}

uint32_t rig_ticks_to_us(const rig_core* core, uint64_t ticks) {
  return (uint32_t)(ticks * 1000u / core->ticks_per_ms);
}

static void update_derived(rig_core* core) {
  const uint64_t ticks = (uint64_t)core->config.limit_debounce * core->port->step_tick_hz / 1000000u;
  core->debounce_ticks = (uint16_t)(ticks > 0xffff ? 0xffff : ticks);
}

void rig_core_init(rig_core* core, const rig_port* port) {
  memset(core, 0, sizeof *core);
  core->port = port;
  core->ticks_per_ms = port->tick_hz / 1000u;
  core->last_tick = port->ticks_now(port->ctx);
  core->fault_axis = 0xff;
  rig_config_defaults(&core->config);
  update_derived(core);
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_axis* a = &core->axis[axis];
    a->encoder_zero = port->encoder_count(port->ctx, axis); /* positions start at 0 at boot */
    port->axis_enable(port->ctx, axis, true);
  }
  core->reset_cause = (uint8_t)port->reset_cause(port->ctx);
  if (core->reset_cause == RIG_RESET_WATCHDOG) {
    rig_safety_fault(core, RIG_FAULT_WATCHDOG_RESET, 0xff);
  }
}

void rig_core_poll(rig_core* core, uint32_t now) {
  core->now += (uint32_t)(now - core->last_tick);
  core->last_tick = now;
  rig_homing_poll(core);
  rig_safety_poll(core);
  rig_motion_poll(core);
  rig_trigger_poll(core);
}

void rig_core_step_tick(rig_core* core) {
  const rig_port* port = core->port;
  const uint32_t inputs = port->read_inputs(port->ctx);
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_profile_tick(&core->axis[axis].profile, port, axis, inputs, core->debounce_ticks);
  }
}

void rig_core_index(rig_core* core, uint8_t axis, int32_t count_at_index) {
  if (axis >= RIG_AXIS_COUNT) return;
  core->axis[axis].index_count = count_at_index;
  core->axis[axis].index_seen = 1;
}

void rig_core_safety_input(rig_core* core) {
  /* The E-stop chain is hard-wired and needs no debounce: freeze every axis now. The limits
   * are debounced by the step tick. */
  const rig_port* port = core->port;
  if (!(port->read_inputs(port->ctx) & RIG_INPUT_ESTOP)) return;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    rig_profile* p = &core->axis[axis].profile;
    if (!p->active) continue;
    p->halt_input = RIG_INPUT_ESTOP;
    p->halted = 1;
    p->active = 0;
    p->velocity = 0;
    p->target = p->position;
  }
}

rig_config_status rig_core_config_set(rig_core* core, uint16_t field, uint8_t axis,
                                      int32_t value, const char** why) {
  if (rig_motion_busy(core)) {
    if (why != NULL) *why = "the configuration cannot change while an axis moves or homes";
    return RIG_CONFIG_BUSY;
  }
  rig_config_status status =
      rig_config_set(&core->config, field, axis, value, core->port->step_tick_hz, why);
  if (status == RIG_CONFIG_OK) {
    update_derived(core);
    /* A new scale invalidates what the step position means: re-derive it. */
    if (field == RIG_CONFIG_COUNTS_PER_REV || field == RIG_CONFIG_STEPS_PER_REV) {
      rig_motion_resync(core, axis);
    }
  }
  return status;
}

rig_config_status rig_core_config_get(const rig_core* core, uint16_t field, uint8_t axis,
                                      int32_t* value) {
  return rig_config_get(&core->config, field, axis, value);
}

static rig_state overall_state(const rig_core* core) {
  if (core->fault != RIG_FAULT_NONE) return RIG_STATE_FAULT;
  if (core->homing_mask != 0) return RIG_STATE_HOMING;
  if (core->trigger.phase != RIG_TRIGGER_IDLE) return RIG_STATE_TRIGGERING;
  bool profile = false, settling = false;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const rig_axis* a = &core->axis[axis];
    if (a->profile.active) profile = true;
    if (a->phase == RIG_AXIS_SETTLING) settling = true;
  }
  if (profile) return RIG_STATE_MOVING;
  if (settling || core->move_active) return RIG_STATE_SETTLING;
  return RIG_STATE_IDLE;
}

void rig_core_status(const rig_core* core, rig_status* status) {
  memset(status, 0, sizeof *status);
  status->state = (uint8_t)overall_state(core);
  status->fault = core->fault;
  status->fault_axis = core->fault_axis;
  status->reset_cause = core->reset_cause;
  status->inputs = core->port->read_inputs(core->port->ctx);
  status->trigger_count = core->trigger.count;
  status->uptime = core->now;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const rig_axis* a = &core->axis[axis];
    rig_axis_status* s = &status->axis[axis];
    s->target = a->target;
    s->step_position = a->profile.position;
    s->commanded = rig_counts_from_steps(&core->config.axis[axis], a->profile.position);
    s->encoder = rig_axis_encoder(core, axis);
    s->homed = a->homed;
    s->moving = a->profile.active;
    s->settled = a->phase == RIG_AXIS_SETTLED;
  }
}

const char* rig_fault_name(rig_fault fault) {
  static const char* const names[RIG_FAULT_COUNT] = {
      "none",       "limit",          "estop",       "driver_fault",
      "following_error", "stall",     "exposure_not_confirmed", "heartbeat_lost",
      "watchdog_reset",  "homing_failed", "not_settled", "trigger_lost"};
  return (unsigned)fault < RIG_FAULT_COUNT ? names[fault] : "unknown";
}
