/* The message table: one descriptor per message, and the generic little-endian codec that
 * walks it. Adding a message = a struct in messages.h, its field list and a table row here. */
#include "goniocal/protocol/messages.h"

#include <string.h>

#include "goniocal/protocol/wire.h"

#define FIELD(type, member, kind, count, unit) \
  {#member, kind, count, (uint16_t)offsetof(type, member), unit, 0}
/* A field appended by minor version `minor` (SPEC.md 7). */
#define FIELD_SINCE(minor, type, member, kind, count, unit) \
  {#member, kind, count, (uint16_t)offsetof(type, member), unit, minor}
#define LAYOUT(type, fields) \
  {#type, fields, (uint8_t)(sizeof(fields) / sizeof (fields)[0]), (uint16_t)sizeof(type)}

static const gp_field response_header_fields[] = {
    FIELD(gp_response_header, request_seq, GP_U8, 1, "seq"),
    FIELD(gp_response_header, status, GP_U8, 1, "gp_status"),
    FIELD(gp_response_header, bad_field, GP_U8, 1, "field index"),
};
static const gp_field link_reset_fields[] = {
    FIELD(gp_link_reset, nonce, GP_U32, 1, ""),
};
static const gp_field identify_fields[] = {
    FIELD(gp_identify_reply, protocol_major, GP_U8, 1, ""),
    FIELD(gp_identify_reply, protocol_minor, GP_U8, 1, ""),
    FIELD(gp_identify_reply, axis_count, GP_U8, 1, "axes"),
    FIELD(gp_identify_reply, capabilities, GP_U32, 1, "GP_CAP_* bits"),
    FIELD(gp_identify_reply, message_table_hash, GP_U32, 1, "CRC-32"),
    FIELD(gp_identify_reply, tick_hz, GP_U32, 1, "Hz"),
    FIELD(gp_identify_reply, firmware_version, GP_TEXT, GP_TEXT_FIELD_SIZE, "ASCII"),
    FIELD(gp_identify_reply, build_id, GP_TEXT, GP_TEXT_FIELD_SIZE, "ASCII"),
    FIELD(gp_identify_reply, mcu_id, GP_BYTES, GP_MCU_ID_SIZE, "bytes"),
    FIELD(gp_identify_reply, board_name, GP_TEXT, GP_TEXT_FIELD_SIZE, "ASCII"),
    FIELD(gp_identify_reply, counts_per_rev, GP_U32, GP_AXIS_COUNT, "counts/rev"),
    FIELD(gp_identify_reply, soft_limit_min, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD(gp_identify_reply, soft_limit_max, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD_SINCE(1, gp_identify_reply, link_window, GP_U8, 1, "frames"),
};
static const gp_field status_fields[] = {
    FIELD(gp_status_reply, state, GP_U8, 1, "gp_rig_state"),
    FIELD(gp_status_reply, fault_cause, GP_U8, 1, "gp_fault_cause"),
    FIELD(gp_status_reply, fault_axis, GP_U8, 1, "axis or 0xFF"),
    FIELD(gp_status_reply, commanded, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD(gp_status_reply, encoder, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD(gp_status_reply, axis_flags, GP_U8, GP_AXIS_COUNT, "GP_AXIS_* bits"),
    FIELD(gp_status_reply, uptime_ticks, GP_U64, 1, "ticks"),
    FIELD(gp_status_reply, trigger_count, GP_U32, 1, "triggers"),
    FIELD(gp_status_reply, crc_errors, GP_U32, 1, "frames"),
    FIELD(gp_status_reply, framing_errors, GP_U32, 1, "frames"),
    FIELD(gp_status_reply, retransmits, GP_U32, 1, "frames"),
    FIELD(gp_status_reply, duplicates, GP_U32, 1, "frames"),
    FIELD(gp_status_reply, out_of_order, GP_U32, 1, "frames"),
    FIELD_SINCE(1, gp_status_reply, target, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD_SINCE(1, gp_status_reply, version_errors, GP_U32, 1, "frames"),
    FIELD_SINCE(1, gp_status_reply, held, GP_U32, 1, "frames"),
    FIELD_SINCE(1, gp_status_reply, rx_overruns, GP_U32, 1, "bytes"),
};
static const gp_field config_get_fields[] = {
    FIELD(gp_config_get_request, param, GP_U16, 1, "gp_param_id"),
};
static const gp_field config_set_fields[] = {
    FIELD(gp_config_set_request, param, GP_U16, 1, "gp_param_id"),
    FIELD(gp_config_set_request, value, GP_I32, 1, "per parameter"),
};
static const gp_field config_reply_fields[] = {
    FIELD(gp_config_reply, param, GP_U16, 1, "gp_param_id"),
    FIELD(gp_config_reply, value, GP_I32, 1, "per parameter"),
};
static const gp_field home_fields[] = {
    FIELD(gp_home_request, axis_mask, GP_U8, 1, "bit n = axis n"),
};
static const gp_field move_fields[] = {
    FIELD(gp_move_request, axis_mask, GP_U8, 1, "bit n = axis n"),
    FIELD(gp_move_request, mode, GP_U8, 1, "0 absolute, 1 relative"),
    FIELD(gp_move_request, flags, GP_U8, 1, "bit 0 trigger when settled"),
    FIELD(gp_move_request, target, GP_I32, GP_AXIS_COUNT, "counts"),
};
static const gp_field heartbeat_fields[] = {
    FIELD(gp_heartbeat, token, GP_U32, 1, "echoed"),
};
static const gp_field bootloader_fields[] = {
    FIELD(gp_enter_bootloader_request, magic, GP_U32, 1, "0x544F4F42"),
};
static const gp_field homed_fields[] = {
    FIELD(gp_homed_event, axis, GP_U8, 1, "axis"),
    FIELD(gp_homed_event, index_position, GP_I32, 1, "counts"),
};
static const gp_field settled_fields[] = {
    FIELD(gp_settled_event, encoder, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD(gp_settled_event, settle_time_ticks, GP_U32, 1, "ticks"),
};
static const gp_field triggered_fields[] = {
    FIELD(gp_triggered_event, trigger_count, GP_U32, 1, "triggers"),
    FIELD(gp_triggered_event, encoder, GP_I32, GP_AXIS_COUNT, "counts"),
    FIELD(gp_triggered_event, settle_time_ticks, GP_U32, 1, "ticks"),
    FIELD(gp_triggered_event, timestamp_ticks, GP_U64, 1, "ticks"),
};
static const gp_field fault_fields[] = {
    FIELD(gp_fault_event, cause, GP_U8, 1, "gp_fault_cause"),
    FIELD(gp_fault_event, axis, GP_U8, 1, "axis or 0xFF"),
    FIELD(gp_fault_event, encoder, GP_I32, GP_AXIS_COUNT, "counts"),
};

const gp_layout gp_response_header_layout = LAYOUT(gp_response_header, response_header_fields);
const gp_layout gp_link_reset_layout = LAYOUT(gp_link_reset, link_reset_fields);
const gp_layout gp_identify_reply_layout = LAYOUT(gp_identify_reply, identify_fields);
const gp_layout gp_status_reply_layout = LAYOUT(gp_status_reply, status_fields);
const gp_layout gp_config_get_request_layout = LAYOUT(gp_config_get_request, config_get_fields);
const gp_layout gp_config_set_request_layout = LAYOUT(gp_config_set_request, config_set_fields);
const gp_layout gp_config_reply_layout = LAYOUT(gp_config_reply, config_reply_fields);
const gp_layout gp_home_request_layout = LAYOUT(gp_home_request, home_fields);
const gp_layout gp_move_request_layout = LAYOUT(gp_move_request, move_fields);
const gp_layout gp_heartbeat_layout = LAYOUT(gp_heartbeat, heartbeat_fields);
const gp_layout gp_enter_bootloader_request_layout = LAYOUT(gp_enter_bootloader_request, bootloader_fields);
const gp_layout gp_homed_event_layout = LAYOUT(gp_homed_event, homed_fields);
const gp_layout gp_settled_event_layout = LAYOUT(gp_settled_event, settled_fields);
const gp_layout gp_triggered_event_layout = LAYOUT(gp_triggered_event, triggered_fields);
const gp_layout gp_fault_event_layout = LAYOUT(gp_fault_event, fault_fields);

/* Rows: link frames, commands (answered by type | 0x80; idempotent ones may be repeated), events. */
#define LINK(type, name, payload, summary) {type, #name, GP_KIND_LINK, payload, NULL, summary, 0, NULL}
#define COMMAND(type, name, request, reply, idempotent, summary) \
  {type, #name, GP_KIND_COMMAND, request, reply, summary, idempotent, #name " reply"}
#define EVENT(type, name, payload, summary) {type, #name, GP_KIND_EVENT, payload, NULL, summary, 0, NULL}
const gp_message_desc gp_message_table[] = {
    LINK(GP_MSG_ACK, ACK, NULL, "acknowledges without data (ack field only)"),
    LINK(GP_MSG_LINK_RESET, LINK_RESET, &gp_link_reset_layout,
         "starts a session: both sides restart sequence numbers at 0"),
    LINK(GP_MSG_LINK_RESET_ACK, LINK_RESET_ACK, &gp_link_reset_layout, "confirms LINK_RESET, echoing its nonce"),
    COMMAND(GP_MSG_IDENTIFY, IDENTIFY, NULL, &gp_identify_reply_layout, 1, "versions, board, axes and capabilities"),
    COMMAND(GP_MSG_GET_STATUS, GET_STATUS, NULL, &gp_status_reply_layout, 1, "state, positions, fault, counters"),
    COMMAND(GP_MSG_CONFIG_GET, CONFIG_GET, &gp_config_get_request_layout, &gp_config_reply_layout, 1,
            "reads one parameter"),
    COMMAND(GP_MSG_CONFIG_SET, CONFIG_SET, &gp_config_set_request_layout, &gp_config_reply_layout, 0,
            "writes one parameter (RAM only)"),
    COMMAND(GP_MSG_HOME, HOME, &gp_home_request_layout, NULL, 0, "homes the axes in the mask; HOMED per axis follows"),
    COMMAND(GP_MSG_MOVE, MOVE, &gp_move_request_layout, NULL, 0, "starts a move; SETTLED (and TRIGGERED) follow"),
    COMMAND(GP_MSG_STOP, STOP, NULL, NULL, 0, "decelerates all axes to a stop"),
    COMMAND(GP_MSG_TRIGGER, TRIGGER, NULL, NULL, 0, "fires the camera trigger now"),
    COMMAND(GP_MSG_CLEAR_FAULT, CLEAR_FAULT, NULL, NULL, 0, "leaves FAULT (some faults: axes must be homed again)"),
    COMMAND(GP_MSG_HEARTBEAT, HEARTBEAT, &gp_heartbeat_layout, &gp_heartbeat_layout, 1,
            "keeps the host watchdog alive"),
    COMMAND(GP_MSG_ENTER_BOOTLOADER, ENTER_BOOTLOADER, &gp_enter_bootloader_request_layout, NULL, 0,
            "replies, then resets into the system bootloader"),
    EVENT(GP_MSG_EVENT_HOMED, HOMED, &gp_homed_event_layout, "an axis found its index"),
    EVENT(GP_MSG_EVENT_SETTLED, SETTLED, &gp_settled_event_layout, "a move ended inside the settle window"),
    EVENT(GP_MSG_EVENT_TRIGGERED, TRIGGERED, &gp_triggered_event_layout, "the camera trigger fired"),
    EVENT(GP_MSG_EVENT_FAULT, FAULT, &gp_fault_event_layout, "the rig entered FAULT"),
};
#undef LINK
#undef COMMAND
#undef EVENT
const size_t gp_message_table_size = sizeof gp_message_table / sizeof gp_message_table[0];

size_t gp_field_wire_size(const gp_field* field) {
  switch (field->kind) {
    case GP_U8: return field->count;
    case GP_U16: return 2u * field->count;
    case GP_U32:
    case GP_I32: return 4u * field->count;
    case GP_U64: return 8u * field->count;
    case GP_TEXT:
    case GP_BYTES: return field->count;
  }
  return 0;
}

size_t gp_layout_wire_size_for_minor(const gp_layout* layout, uint8_t minor) {
  size_t size = 0;
  if (layout == NULL) return 0;
  for (uint8_t i = 0; i < layout->field_count; ++i) {
    if (layout->fields[i].since_minor <= minor) size += gp_field_wire_size(&layout->fields[i]);
  }
  return size;
}

size_t gp_layout_wire_size(const gp_layout* layout) {
  size_t size = 0;
  if (layout == NULL) return 0;
  for (uint8_t i = 0; i < layout->field_count; ++i) size += gp_field_wire_size(&layout->fields[i]);
  return size;
}

const gp_message_desc* gp_find_message(uint8_t type) {
  for (size_t i = 0; i < gp_message_table_size; ++i) {
    if (gp_message_table[i].type == type) return &gp_message_table[i];
  }
  return NULL;
}

const char* gp_message_name(uint8_t type) {
  /* Static strings only: no buffer, so safe from any thread. */
  const gp_message_desc* desc = gp_find_message(type);
  if (desc != NULL) return desc->name;
  if ((type & GP_RESPONSE_BIT) != 0) {
    desc = gp_find_message((uint8_t)(type & (uint8_t)~GP_RESPONSE_BIT));
    if (desc != NULL && desc->kind == GP_KIND_COMMAND) return desc->reply_name;
  }
  return "unknown message";
}

const char* gp_status_name(uint8_t status) {
  static const char* const names[] = {"ok", "unknown message", "bad length", "bad value",
                                      "not homed", "busy", "fault active", "out of limits",
                                      "not supported", "internal error"};
  return status < sizeof names / sizeof names[0] ? names[status] : "unknown status";
}

const char* gp_fault_name(uint8_t cause) {
  static const char* const names[] = {"none", "following error", "limit switch", "encoder",
                                      "settle timeout", "heartbeat lost", "motor driver",
                                      "emergency stop", "stall", "exposure not confirmed",
                                      "watchdog reset", "trigger lost"};
  return cause < sizeof names / sizeof names[0] ? names[cause] : "unknown fault";
}

const char* gp_state_name(uint8_t state) {
  static const char* const names[] = {"unhomed", "homing", "ready", "moving", "settling", "fault", "triggering"};
  return state < sizeof names / sizeof names[0] ? names[state] : "unknown state";
}

static uint32_t hash_text(uint32_t crc, const char* text) {
  return gp_crc32_update(crc, (const uint8_t*)text, strlen(text) + 1u);
}

static uint32_t hash_layout(uint32_t crc, const gp_layout* layout) {
  uint8_t bytes[2];
  if (layout == NULL) return hash_text(crc, "-");
  crc = hash_text(crc, layout->name);
  for (uint8_t i = 0; i < layout->field_count; ++i) {
    crc = hash_text(crc, layout->fields[i].name);
    bytes[0] = (uint8_t)layout->fields[i].kind;
    bytes[1] = layout->fields[i].count;
    crc = gp_crc32_update(crc, bytes, 2);
  }
  return crc;
}

uint32_t gp_message_table_hash(void) {
  uint32_t crc = hash_layout(0u, &gp_response_header_layout);
  for (size_t i = 0; i < gp_message_table_size; ++i) {
    const gp_message_desc* desc = &gp_message_table[i];
    uint8_t type = desc->type;
    crc = gp_crc32_update(crc, &type, 1);
    crc = hash_text(crc, desc->name);
    crc = hash_layout(crc, desc->request);
    crc = hash_layout(crc, desc->reply);
  }
  return crc;
}

static void put_field(const gp_field* field, const uint8_t* base, uint8_t* out) {
  const uint8_t* src = base + field->offset;
  for (uint8_t i = 0; i < field->count; ++i) {
    switch (field->kind) {
      case GP_U8: out[i] = src[i]; break;
      case GP_U16: {
        uint16_t v;
        memcpy(&v, src + 2u * i, 2);
        gp_put_u16(out + 2u * i, v);
        break;
      }
      case GP_U32:
      case GP_I32: {
        uint32_t v;
        memcpy(&v, src + 4u * i, 4);
        gp_put_u32(out + 4u * i, v);
        break;
      }
      case GP_U64: {
        uint64_t v;
        memcpy(&v, src + 8u * i, 8);
        gp_put_u64(out + 8u * i, v);
        break;
      }
      case GP_TEXT:
      case GP_BYTES: memcpy(out, src, field->count); return;
    }
  }
}

static void get_field(const gp_field* field, const uint8_t* in, uint8_t* base) {
  uint8_t* dst = base + field->offset;
  for (uint8_t i = 0; i < field->count; ++i) {
    switch (field->kind) {
      case GP_U8: dst[i] = in[i]; break;
      case GP_U16: {
        uint16_t v = gp_get_u16(in + 2u * i);
        memcpy(dst + 2u * i, &v, 2);
        break;
      }
      case GP_U32:
      case GP_I32: {
        uint32_t v = gp_get_u32(in + 4u * i);
        memcpy(dst + 4u * i, &v, 4);
        break;
      }
      case GP_U64: {
        uint64_t v = gp_get_u64(in + 8u * i);
        memcpy(dst + 8u * i, &v, 8);
        break;
      }
      case GP_TEXT:
      case GP_BYTES: memcpy(dst, in, field->count); return;
    }
  }
}

size_t gp_encode(const gp_layout* layout, const void* value, uint8_t* out, size_t cap) {
  size_t size = gp_layout_wire_size(layout);
  if (size > cap) return 0;
  size_t at = 0;
  for (uint8_t i = 0; layout != NULL && i < layout->field_count; ++i) {
    put_field(&layout->fields[i], (const uint8_t*)value, out + at);
    at += gp_field_wire_size(&layout->fields[i]);
  }
  return size;
}

gp_status gp_decode(const gp_layout* layout, const uint8_t* in, size_t len, void* value) {
  if (len < gp_layout_wire_size(layout)) return GP_STATUS_BAD_LENGTH;
  if (layout == NULL) return GP_STATUS_OK;
  memset(value, 0, layout->struct_size);
  size_t at = 0;
  for (uint8_t i = 0; i < layout->field_count; ++i) {
    get_field(&layout->fields[i], in + at, (uint8_t*)value);
    at += gp_field_wire_size(&layout->fields[i]);
  }
  return GP_STATUS_OK;
}

gp_status gp_decode_for_minor(const gp_layout* layout, uint8_t minor, const uint8_t* in, size_t len,
                              void* value, uint8_t* fields_decoded) {
  if (fields_decoded != NULL) *fields_decoded = 0;
  if (len < gp_layout_wire_size_for_minor(layout, minor)) return GP_STATUS_BAD_LENGTH;
  if (layout == NULL) return GP_STATUS_OK;
  memset(value, 0, layout->struct_size);
  size_t at = 0;
  uint8_t i = 0;
  for (; i < layout->field_count && at + gp_field_wire_size(&layout->fields[i]) <= len; ++i) {
    get_field(&layout->fields[i], in + at, (uint8_t*)value);
    at += gp_field_wire_size(&layout->fields[i]);
  }
  if (fields_decoded != NULL) *fields_decoded = i;
  return GP_STATUS_OK;
}

size_t gp_encode_response(const gp_response_header* header, const gp_layout* body_layout,
                          const void* body, uint8_t* out, size_t cap) {
  size_t n = gp_encode(&gp_response_header_layout, header, out, cap);
  if (n == 0) return 0;
  if (header->status != GP_STATUS_OK || body_layout == NULL) return n;
  size_t body_size = gp_layout_wire_size(body_layout);
  if (body_size == 0) return n;
  size_t m = gp_encode(body_layout, body, out + n, cap - n);
  return m == 0 ? 0 : n + m;
}

gp_status gp_decode_response(const uint8_t* in, size_t len, gp_response_header* header,
                             const gp_layout* body_layout, void* body) {
  gp_status s = gp_decode(&gp_response_header_layout, in, len, header);
  if (s != GP_STATUS_OK) return s;
  if (header->status != GP_STATUS_OK || body_layout == NULL || body == NULL) return GP_STATUS_OK;
  size_t head = gp_layout_wire_size(&gp_response_header_layout);
  return gp_decode(body_layout, in + head, len - head, body);
}
