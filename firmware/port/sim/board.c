/* The simulated board: see board.h. */
#include "board.h"

#include <string.h>

static uint32_t port_ticks_now(void* ctx) { return (uint32_t)((sim_board*)ctx)->now; }

static void port_axis_enable(void* ctx, uint8_t axis, bool enabled) {
  ((sim_board*)ctx)->axis[axis].enabled = enabled;
}

static void port_axis_direction(void* ctx, uint8_t axis, bool positive) {
  ((sim_board*)ctx)->axis[axis].direction_positive = positive;
}

static void port_axis_step(void* ctx, uint8_t axis) { sim_axis_step(&((sim_board*)ctx)->axis[axis]); }

static int32_t port_encoder_count(void* ctx, uint8_t axis) {
  return ((sim_board*)ctx)->axis[axis].count;
}

static uint32_t port_read_inputs(void* ctx) {
  const sim_board* b = ctx;
  uint32_t inputs = 0;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (sim_axis_limit_neg(&b->axis[axis])) inputs |= RIG_INPUT_LIMIT_NEG(axis);
    if (sim_axis_limit_pos(&b->axis[axis])) inputs |= RIG_INPUT_LIMIT_POS(axis);
    if (b->driver_fault[axis]) inputs |= RIG_INPUT_DRIVER_FAULT(axis);
  }
  if (b->estop) inputs |= RIG_INPUT_ESTOP;
  if (b->exposure_active) inputs |= RIG_INPUT_EXPOSURE;
  return inputs;
}

static void port_trigger_fire(void* ctx, uint32_t delay_ticks, uint32_t width_ticks) {
  sim_board* b = ctx;
  b->last_trigger_fire = b->now;
  b->trigger_pending = true;
  b->trigger_rise_at = b->now + delay_ticks;
  b->trigger_width = width_ticks;
}

static size_t port_serial_write(void* ctx, const uint8_t* data, size_t len) {
  sim_board* b = ctx;
  return b->serial_out != NULL ? b->serial_out(b->serial_user, data, len) : len;
}

static void port_watchdog_kick(void* ctx) { ++((sim_board*)ctx)->watchdog_kicks; }
static rig_reset_cause port_reset_cause(void* ctx) { return ((sim_board*)ctx)->reset_cause; }
static void port_status_led(void* ctx, bool on) { ((sim_board*)ctx)->led = on; }
/* Single-threaded: the "ISRs" run between polls, never inside them. */
static uint32_t port_irq_save(void* ctx) {
  (void)ctx;
  return 0;
}
static void port_irq_restore(void* ctx, uint32_t saved) {
  (void)ctx;
  (void)saved;
}

void sim_board_init(sim_board* b, const sim_axis_params params[RIG_AXIS_COUNT]) {
  memset(b, 0, sizeof *b);
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) sim_axis_init(&b->axis[axis], &params[axis]);
  b->exposure_delay_us = 30;
  b->exposure_us = 2000;
  b->reset_cause = RIG_RESET_POWER_ON;
  b->info.board = "goniocal-sim";
  b->info.firmware_version = "0.1.0";
  b->info.build_id = "sim";
  for (int i = 0; i < 12; ++i) b->info.mcu_id[i] = (uint8_t)(0xA0 + i);
  b->info.capabilities = 0x00000008u; /* GP_CAP_EMULATED */
  rig_port* p = &b->port;
  p->ctx = b;
  p->tick_hz = SIM_TICK_HZ;
  p->step_tick_hz = SIM_STEP_TICK_HZ;
  p->ticks_now = port_ticks_now;
  p->axis_enable = port_axis_enable;
  p->axis_direction = port_axis_direction;
  p->axis_step = port_axis_step;
  p->encoder_count = port_encoder_count;
  p->read_inputs = port_read_inputs;
  p->trigger_fire = port_trigger_fire;
  p->serial_write = port_serial_write;
  p->watchdog_kick = port_watchdog_kick;
  p->reset_cause = port_reset_cause;
  p->status_led = port_status_led;
  p->enter_bootloader = NULL;
  p->irq_save = port_irq_save;
  p->irq_restore = port_irq_restore;
  p->board = &b->info;
}

void sim_board_set_hooks(sim_board* b, const sim_core_hooks* hooks) { b->hooks = *hooks; }

static void core_step_tick(void* core) { rig_core_step_tick(core); }
static void core_index(void* core, uint8_t axis, int32_t count) { rig_core_index(core, axis, count); }
static void core_trigger_edge(void* core, uint32_t tick, int32_t psi, int32_t phi) {
  rig_core_trigger_edge(core, tick, psi, phi);
}
static void core_exposure_edge(void* core, uint32_t tick, bool active) { rig_core_exposure_edge(core, tick, active); }
static void core_safety_input(void* core) { rig_core_safety_input(core); }

void sim_board_attach_core(sim_board* b, rig_core* core) {
  const sim_core_hooks hooks = {core, core_step_tick, core_index, core_trigger_edge, core_exposure_edge,
                                core_safety_input};
  sim_board_set_hooks(b, &hooks);
}

bool sim_board_add_trigger_hook(sim_board* b, sim_trigger_hook hook, void* user) {
  if (b->trigger_hook_count == SIM_MAX_TRIGGER_HOOKS) return false;
  b->trigger_hooks[b->trigger_hook_count] = hook;
  b->trigger_users[b->trigger_hook_count] = user;
  ++b->trigger_hook_count;
  return true;
}

static void trigger_edge(sim_board* b) {
  b->trigger_pending = false;
  ++b->trigger_pulses;
  sim_trigger_info info;
  info.pulse = b->trigger_pulses;
  info.tick = b->trigger_rise_at;
  info.width_ticks = b->trigger_width;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    info.true_deg[axis] = b->axis[axis].angle_deg;
    info.raw_count[axis] = b->axis[axis].count;
  }
  if (b->hooks.trigger_edge != NULL) {
    b->hooks.trigger_edge(b->hooks.user, (uint32_t)info.tick, info.raw_count[0], info.raw_count[1]);
  }
  for (int i = 0; i < b->trigger_hook_count; ++i) b->trigger_hooks[i](b->trigger_users[i], &info);
  if (!b->exposure_never) {
    b->exposure_pending = true;
    b->exposure_start_at = info.tick + b->exposure_delay_us;
    b->exposure_end_at = b->exposure_start_at + b->exposure_us;
  }
}

static void exposure_edges(sim_board* b) {
  if (b->exposure_pending && b->now >= b->exposure_start_at) {
    b->exposure_pending = false;
    b->exposure_active = true;
    if (b->hooks.exposure_edge != NULL) {
      b->hooks.exposure_edge(b->hooks.user, (uint32_t)b->exposure_start_at, true);
    }
  }
  if (b->exposure_active && b->now >= b->exposure_end_at) {
    b->exposure_active = false;
    if (b->hooks.exposure_edge != NULL) {
      b->hooks.exposure_edge(b->hooks.user, (uint32_t)b->exposure_end_at, false);
    }
  }
}

void sim_board_tick(sim_board* b) {
  const uint32_t period = SIM_TICK_HZ / SIM_STEP_TICK_HZ;
  b->now += period;
  if (b->hooks.step_tick != NULL) b->hooks.step_tick(b->hooks.user);
  const double dt = 1.0 / SIM_STEP_TICK_HZ;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    sim_axis* a = &b->axis[axis];
    if (sim_axis_advance(a, dt) && b->hooks.index != NULL) {
      b->hooks.index(b->hooks.user, axis, a->index_count);
    }
  }
  if (b->trigger_pending && b->now >= b->trigger_rise_at) trigger_edge(b);
  exposure_edges(b);
}

void sim_board_run(sim_board* b, uint64_t ticks, void (*poll)(void*), void* poll_user,
                   uint32_t poll_every) {
  const uint32_t period = SIM_TICK_HZ / SIM_STEP_TICK_HZ;
  uint64_t since_poll = 0;
  for (uint64_t t = 0; t < ticks; t += period) {
    sim_board_tick(b);
    since_poll += period;
    if (since_poll >= poll_every && poll != NULL) {
      since_poll = 0;
      poll(poll_user);
    }
  }
}

void sim_board_set_estop(sim_board* b, bool pressed) {
  b->estop = pressed;
  if (b->hooks.safety_input != NULL) b->hooks.safety_input(b->hooks.user);
}

void sim_board_set_driver_fault(sim_board* b, uint8_t axis, bool fault) {
  b->driver_fault[axis] = fault;
  b->axis[axis].stalled = fault;
  if (b->hooks.safety_input != NULL) b->hooks.safety_input(b->hooks.user);
}

double sim_board_true_counts(const sim_board* b, uint8_t axis, double angle_deg) {
  const sim_axis_params* p = &b->axis[axis].p;
  return (angle_deg - p->index_deg) / 360.0 * p->counts_per_rev;
}
