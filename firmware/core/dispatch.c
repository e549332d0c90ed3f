/* The command dispatcher: protocol messages in, core calls, responses and events out.
 * Every command is answered by its type | GP_RESPONSE_BIT with gp_response_header first. */
#include <string.h>

#include "firmware_internal.h"

static uint8_t gp_fault_of(uint8_t fault) {
  switch ((rig_fault)fault) {
    case RIG_FAULT_NONE: return GP_FAULT_NONE;
    case RIG_FAULT_LIMIT: return GP_FAULT_LIMIT_SWITCH;
    case RIG_FAULT_ESTOP: return GP_FAULT_EMERGENCY_STOP;
    case RIG_FAULT_DRIVER: return GP_FAULT_DRIVER;
    case RIG_FAULT_FOLLOWING_ERROR: return GP_FAULT_FOLLOWING_ERROR;
    case RIG_FAULT_STALL: return GP_FAULT_STALL;
    case RIG_FAULT_EXPOSURE: return GP_FAULT_EXPOSURE;
    case RIG_FAULT_HEARTBEAT: return GP_FAULT_HEARTBEAT_LOST;
    case RIG_FAULT_WATCHDOG_RESET: return GP_FAULT_WATCHDOG_RESET;
    case RIG_FAULT_HOMING: return GP_FAULT_ENCODER; /* no index found */
    case RIG_FAULT_NOT_SETTLED: return GP_FAULT_SETTLE_TIMEOUT;
    case RIG_FAULT_TRIGGER_LOST: return GP_FAULT_TRIGGER_LOST;
  }
  return GP_FAULT_NONE;
}

static uint8_t gp_state_of(const rig_status* status) {
  switch ((rig_state)status->state) {
    case RIG_STATE_FAULT: return GP_STATE_FAULT;
    case RIG_STATE_HOMING: return GP_STATE_HOMING;
    case RIG_STATE_MOVING: return GP_STATE_MOVING;
    case RIG_STATE_SETTLING: return GP_STATE_SETTLING;
    case RIG_STATE_TRIGGERING: return GP_STATE_TRIGGERING;
    case RIG_STATE_IDLE: break;
  }
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!status->axis[axis].homed) return GP_STATE_UNHOMED;
  }
  return GP_STATE_READY;
}

static uint32_t ticks_of_us(const rig_firmware* fw, uint32_t us) {
  return (uint32_t)((uint64_t)us * fw->core.port->tick_hz / 1000000u);
}

static void respond(rig_firmware* fw, uint8_t type, uint8_t seq, uint8_t status,
                    uint8_t bad_field, const gp_layout* layout, const void* body) {
  uint8_t payload[GP_MAX_PAYLOAD];
  gp_response_header header = {seq, status, bad_field};
  const size_t n = gp_encode_response(&header, layout, body, payload, sizeof payload);
  /* hold_when_window_full guarantees a free slot for the answer to a delivered command. */
  (void)gp_link_send(&fw->link, (uint8_t)(type | GP_RESPONSE_BIT), payload, n,
                     rig_firmware_now_ms(fw), NULL);
}

static void copy_text(char* out, const char* text) {
  memset(out, 0, GP_TEXT_FIELD_SIZE);
  if (text == NULL) return;
  size_t n = strlen(text);
  memcpy(out, text, n < GP_TEXT_FIELD_SIZE ? n : GP_TEXT_FIELD_SIZE); /* a full field: no NUL */
}

static void identify(rig_firmware* fw, gp_identify_reply* reply) {
  const rig_port* port = fw->core.port;
  const rig_board_info* board = port->board;
  memset(reply, 0, sizeof *reply);
  reply->protocol_major = GP_PROTOCOL_VERSION_MAJOR;
  reply->protocol_minor = GP_PROTOCOL_VERSION_MINOR;
  reply->axis_count = RIG_AXIS_COUNT;
  reply->capabilities = GP_CAP_HARDWARE_TRIGGER | GP_CAP_INDEX_HOMING |
                        (port->enter_bootloader != NULL ? GP_CAP_BOOTLOADER : 0u) |
                        (board != NULL ? board->capabilities : 0u);
  reply->message_table_hash = gp_message_table_hash();
  reply->tick_hz = port->tick_hz;
  if (board != NULL) {
    copy_text(reply->firmware_version, board->firmware_version);
    copy_text(reply->build_id, board->build_id);
    copy_text(reply->board_name, board->board);
    memcpy(reply->mcu_id, board->mcu_id, GP_MCU_ID_SIZE);
  }
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const rig_axis_config* cfg = &fw->core.config.axis[axis];
    reply->counts_per_rev[axis] = (uint32_t)cfg->counts_per_rev;
    reply->soft_limit_min[axis] = cfg->soft_limit_min;
    reply->soft_limit_max[axis] = cfg->soft_limit_max;
  }
  reply->link_window = RIG_LINK_WINDOW;
}

static void status(rig_firmware* fw, gp_status_reply* reply) {
  rig_status s;
  rig_core_status(&fw->core, &s);
  memset(reply, 0, sizeof *reply);
  reply->state = gp_state_of(&s);
  reply->fault_cause = gp_fault_of(s.fault);
  reply->fault_axis = s.fault_axis;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    reply->commanded[axis] = s.axis[axis].commanded;
    reply->encoder[axis] = s.axis[axis].encoder;
    reply->axis_flags[axis] = (uint8_t)((s.axis[axis].homed ? GP_AXIS_HOMED : 0u) |
                                        (s.axis[axis].moving ? GP_AXIS_MOVING : 0u) |
                                        (s.axis[axis].settled ? GP_AXIS_SETTLED : 0u));
  }
  reply->uptime_ticks = s.uptime;
  reply->trigger_count = s.trigger_count;
  const gp_link_counters* c = gp_link_get_counters(&fw->link);
  reply->crc_errors = c->crc_errors;
  reply->framing_errors = c->framing_errors;
  reply->retransmits = c->retransmits;
  reply->duplicates = c->duplicates;
  reply->out_of_order = c->out_of_order;
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) reply->target[axis] = s.axis[axis].target;
  reply->version_errors = c->version_errors;
  reply->held = c->held;
  reply->rx_overruns = fw->rx_overruns;
}

/* ---- CONFIG_GET / CONFIG_SET ------------------------------------------------------------ */

/* counts/s (the wire) <-> steps/s (the core), by the axis' counts and steps per revolution. */
static int32_t scale(int64_t value, int64_t to, int64_t from) {
  const int64_t v = (value * to + (value >= 0 ? from / 2 : -from / 2)) / from;
  return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
}

static uint8_t config_status(rig_config_status s, uint8_t* bad_field) {
  switch (s) {
    case RIG_CONFIG_OK: return GP_STATUS_OK;
    case RIG_CONFIG_BUSY: return GP_STATUS_BUSY;
    case RIG_CONFIG_UNKNOWN_FIELD:
    case RIG_CONFIG_BAD_AXIS: *bad_field = 1; return GP_STATUS_BAD_VALUE;
    case RIG_CONFIG_OUT_OF_RANGE:
    case RIG_CONFIG_INCONSISTENT: *bad_field = 2; return GP_STATUS_BAD_VALUE;
  }
  return GP_STATUS_INTERNAL;
}

/* CONFIG_GET and CONFIG_SET by the protocol's parameter table (goniocal/protocol/params.h). */
static uint8_t config_get(rig_firmware* fw, uint16_t param, int32_t* value, uint8_t* bad_field) {
  gp_param_target t;
  if (!gp_param_resolve(param, &t)) {
    *bad_field = 1;
    return GP_STATUS_BAD_VALUE;
  }
  int32_t raw = 0;
  uint8_t st = config_status(rig_core_config_get(&fw->core, t.field->id, t.axis, &raw), bad_field);
  if (st != GP_STATUS_OK) return st;
  const rig_axis_config* cfg = &fw->core.config.axis[t.axis];
  const bool scaled = t.named != NULL && t.named->scale == GP_SCALE_STEPS_AS_COUNTS;
  *value = scaled ? scale(raw, cfg->counts_per_rev, cfg->steps_per_rev) : raw;
  return GP_STATUS_OK;
}

/* All or nothing: a parameter of both axes that one axis refuses leaves the other unchanged. */
static uint8_t config_set(rig_firmware* fw, uint16_t param, int32_t value, uint8_t* bad_field) {
  gp_param_target t;
  if (!gp_param_resolve(param, &t)) {
    *bad_field = 1;
    return GP_STATUS_BAD_VALUE;
  }
  const rig_config before = fw->core.config;
  const bool all = t.named != NULL && t.named->both_axes;
  const uint8_t last_axis = all ? RIG_AXIS_COUNT - 1u : t.axis;
  for (uint8_t axis = t.axis; axis <= last_axis; ++axis) {
    const rig_axis_config* cfg = &fw->core.config.axis[axis];
    const bool scaled = t.named != NULL && t.named->scale == GP_SCALE_STEPS_AS_COUNTS;
    const int32_t raw = scaled ? scale(value, cfg->steps_per_rev, cfg->counts_per_rev) : value;
    const uint8_t st = config_status(rig_core_config_set(&fw->core, t.field->id, axis, raw, NULL),
                                     bad_field);
    if (st != GP_STATUS_OK) {
      fw->core.config = before; /* only fields without derived state reach a second axis */
      return st;
    }
  }
  return GP_STATUS_OK;
}

/* ---- commands --------------------------------------------------------------------------- */

static uint8_t result_status(rig_result r, uint8_t* bad_field, uint8_t mask_field,
                             uint8_t target_field) {
  switch (r) {
    case RIG_OK: return GP_STATUS_OK;
    case RIG_ERR_BUSY: return GP_STATUS_BUSY;
    case RIG_ERR_NOT_HOMED: return GP_STATUS_NOT_HOMED;
    case RIG_ERR_FAULTED:
    case RIG_ERR_CONDITION_ACTIVE: return GP_STATUS_FAULT_ACTIVE;
    case RIG_ERR_OUT_OF_RANGE: *bad_field = target_field; return GP_STATUS_OUT_OF_LIMITS;
    case RIG_ERR_BAD_ARGUMENT: *bad_field = mask_field; return GP_STATUS_BAD_VALUE;
    case RIG_ERR_UNSUPPORTED: return GP_STATUS_NOT_SUPPORTED;
  }
  return GP_STATUS_INTERNAL;
}

void rig_dispatch_deliver(void* user, uint8_t type, uint8_t seq, const uint8_t* payload,
                          size_t len) {
  rig_firmware* fw = user;
  rig_core_host_alive(&fw->core);
  const gp_message_desc* desc = gp_find_message(type);
  if (type < GP_MSG_COMMAND_FIRST || type > GP_MSG_COMMAND_LAST) {
    return; /* not a command type: no reply could be told from a real one (SPEC 6.1); acked only */
  }
  if (desc == NULL || desc->kind != GP_KIND_COMMAND) {
    respond(fw, type, seq, GP_STATUS_UNKNOWN_MESSAGE, 0, NULL, NULL);
    return;
  }
  union {
    gp_config_get_request config_get;
    gp_config_set_request config_set;
    gp_home_request home;
    gp_move_request move;
    gp_heartbeat heartbeat;
    gp_enter_bootloader_request bootloader;
  } request;
  if (gp_decode(desc->request, payload, len, &request) != GP_STATUS_OK) {
    respond(fw, type, seq, GP_STATUS_BAD_LENGTH, 0, NULL, NULL);
    return;
  }
  uint8_t st = GP_STATUS_OK, bad = 0;
  switch ((gp_message_type)type) {
    case GP_MSG_IDENTIFY: {
      gp_identify_reply reply;
      identify(fw, &reply);
      respond(fw, type, seq, GP_STATUS_OK, 0, desc->reply, &reply);
      return;
    }
    case GP_MSG_GET_STATUS: {
      gp_status_reply reply;
      status(fw, &reply);
      respond(fw, type, seq, GP_STATUS_OK, 0, desc->reply, &reply);
      return;
    }
    case GP_MSG_CONFIG_GET:
    case GP_MSG_CONFIG_SET: {
      gp_config_reply reply;
      reply.param = type == GP_MSG_CONFIG_GET ? request.config_get.param : request.config_set.param;
      if (type == GP_MSG_CONFIG_SET) st = config_set(fw, reply.param, request.config_set.value, &bad);
      if (st == GP_STATUS_OK) st = config_get(fw, reply.param, &reply.value, &bad);
      respond(fw, type, seq, st, bad, desc->reply, &reply);
      return;
    }
    case GP_MSG_HOME:
      st = result_status(rig_core_home(&fw->core, request.home.axis_mask), &bad, 1, 1);
      break;
    case GP_MSG_MOVE: {
      const gp_move_request* m = &request.move;
      if (m->mode > GP_MOVE_RELATIVE) {
        st = GP_STATUS_BAD_VALUE, bad = 2;
      } else if (m->flags & ~GP_MOVE_TRIGGER_WHEN_SETTLED) {
        st = GP_STATUS_BAD_VALUE, bad = 3;
      } else {
        rig_move_request r;
        r.axis_mask = m->axis_mask;
        r.relative = m->mode == GP_MOVE_RELATIVE;
        r.trigger_when_settled = (m->flags & GP_MOVE_TRIGGER_WHEN_SETTLED) != 0;
        for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) r.counts[axis] = m->target[axis];
        st = result_status(rig_core_move(&fw->core, &r), &bad, 1, 4);
      }
      break;
    }
    case GP_MSG_STOP:
      st = result_status(rig_core_stop(&fw->core), &bad, 0, 0);
      break;
    case GP_MSG_TRIGGER:
      st = result_status(rig_core_trigger(&fw->core), &bad, 0, 0);
      break;
    case GP_MSG_CLEAR_FAULT:
      st = result_status(rig_core_clear_fault(&fw->core), &bad, 0, 0);
      break;
    case GP_MSG_HEARTBEAT:
      respond(fw, type, seq, GP_STATUS_OK, 0, desc->reply, &request.heartbeat);
      return;
    case GP_MSG_ENTER_BOOTLOADER:
      if (request.bootloader.magic != GP_BOOTLOADER_MAGIC) {
        st = GP_STATUS_BAD_VALUE, bad = 1;
      } else if (fw->core.port->enter_bootloader == NULL) {
        st = GP_STATUS_NOT_SUPPORTED;
      } else if (rig_core_busy(&fw->core)) {
        st = GP_STATUS_BUSY;
      } else {
        fw->bootloader_pending = 1;
        fw->bootloader_at = fw->core.now + GP_BOOTLOADER_ACK_WAIT_MS * fw->core.ticks_per_ms;
      }
      break;
    default:
      st = GP_STATUS_UNKNOWN_MESSAGE;
      break;
  }
  respond(fw, type, seq, st, bad, NULL, NULL);
}

void rig_dispatch_events(rig_firmware* fw) {
  if (gp_link_get_state(&fw->link) != GP_LINK_UP) return;
  /* Keep one slot of the window for the answer to the next command. */
  while (gp_link_in_flight(&fw->link) + 1u < RIG_LINK_WINDOW) {
    rig_event e;
    if (!rig_core_next_event(&fw->core, &e)) return;
    uint8_t payload[GP_MAX_PAYLOAD];
    size_t n = 0;
    uint8_t type = 0;
    switch ((rig_event_type)e.type) {
      case RIG_EVENT_HOMED: {
        gp_homed_event ev = {0, 0};
        ev.axis = (uint8_t)(e.axis_mask & 2u ? 1u : 0u);
        ev.index_position = e.index_position;
        type = GP_MSG_EVENT_HOMED;
        n = gp_encode(&gp_homed_event_layout, &ev, payload, sizeof payload);
        break;
      }
      case RIG_EVENT_SETTLED: {
        gp_settled_event ev;
        memcpy(ev.encoder, e.position, sizeof ev.encoder);
        ev.settle_time_ticks = ticks_of_us(fw, e.settle_time_us);
        type = GP_MSG_EVENT_SETTLED;
        n = gp_encode(&gp_settled_event_layout, &ev, payload, sizeof payload);
        break;
      }
      case RIG_EVENT_TRIGGERED: {
        gp_triggered_event ev;
        ev.trigger_count = e.trigger_count;
        memcpy(ev.encoder, e.position, sizeof ev.encoder);
        ev.settle_time_ticks = ticks_of_us(fw, e.settle_time_us);
        ev.timestamp_ticks = e.timestamp;
        type = GP_MSG_EVENT_TRIGGERED;
        n = gp_encode(&gp_triggered_event_layout, &ev, payload, sizeof payload);
        break;
      }
      case RIG_EVENT_FAULT: {
        gp_fault_event ev;
        ev.cause = gp_fault_of(e.fault);
        ev.axis = e.axis_mask == 0 ? GP_NO_AXIS : (e.axis_mask & 2u ? 1u : 0u);
        memcpy(ev.encoder, e.position, sizeof ev.encoder);
        type = GP_MSG_EVENT_FAULT;
        n = gp_encode(&gp_fault_event_layout, &ev, payload, sizeof payload);
        break;
      }
    }
    if (type != 0) (void)gp_link_send(&fw->link, type, payload, n, rig_firmware_now_ms(fw), NULL);
  }
}
