/* goniocal wire protocol, layer 3: the messages (SPEC.md section 6).
 *
 * Every payload is a fixed sequence of little-endian fields with no padding. The C structs
 * below hold the decoded values; one descriptor table (gp_message_table) lists, per message,
 * its fields in wire order, and the generic codec gp_encode/gp_decode walks it. The same
 * table feeds SPEC.md's message tables and the message-table hash reported by IDENTIFY. */
#ifndef GONIOCAL_PROTOCOL_MESSAGES_H
#define GONIOCAL_PROTOCOL_MESSAGES_H

#include <stddef.h>
#include <stdint.h>

#include "goniocal/protocol/params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GP_AXIS_COUNT 2u /* axis 0: psi, outer frame, about the horizontal axis; axis 1: phi, inner frame, about the vertical axis */
#define GP_AXIS_MASK_ALL 0x03u
#define GP_TEXT_FIELD_SIZE 16u /* NUL-padded ASCII; a full field has no NUL */
#define GP_MCU_ID_SIZE 12u     /* STM32 96-bit unique id */
#define GP_NO_AXIS 0xFFu
#define GP_BOOTLOADER_MAGIC 0x544F4F42u /* "BOOT" little-endian: guards ENTER_BOOTLOADER */
#define GP_RESPONSE_BIT 0x80u           /* response type = command type | GP_RESPONSE_BIT */
#define GP_MSG_COMMAND_FIRST 0x10u      /* command types: 0x10..0x3F (SPEC.md 6.1) */
#define GP_MSG_COMMAND_LAST 0x3Fu
#define GP_BOOTLOADER_ACK_WAIT_MS 100u  /* ENTER_BOOTLOADER: reset once the reply is acked, or after this */

typedef enum gp_message_type {
  /* link control (unreliable, SPEC.md section 5) */
  GP_MSG_ACK = 0x00,
  GP_MSG_LINK_RESET = 0x01,
  GP_MSG_LINK_RESET_ACK = 0x02,
  /* host -> MCU commands; each is answered by type | 0x80 */
  GP_MSG_IDENTIFY = 0x10,
  GP_MSG_GET_STATUS = 0x11,
  GP_MSG_CONFIG_GET = 0x12,
  GP_MSG_CONFIG_SET = 0x13,
  GP_MSG_HOME = 0x14,
  GP_MSG_MOVE = 0x15,
  GP_MSG_STOP = 0x16,
  GP_MSG_TRIGGER = 0x17,
  GP_MSG_CLEAR_FAULT = 0x18,
  GP_MSG_HEARTBEAT = 0x19,
  GP_MSG_ENTER_BOOTLOADER = 0x1A,
  /* MCU -> host events */
  GP_MSG_EVENT_HOMED = 0x40,
  GP_MSG_EVENT_SETTLED = 0x41,
  GP_MSG_EVENT_TRIGGERED = 0x42,
  GP_MSG_EVENT_FAULT = 0x43
} gp_message_type;

typedef enum gp_status {
  GP_STATUS_OK = 0,
  GP_STATUS_UNKNOWN_MESSAGE = 1, /* type not a known command */
  GP_STATUS_BAD_LENGTH = 2,      /* payload shorter than the message's fields */
  GP_STATUS_BAD_VALUE = 3,       /* a field out of range; bad_field names it */
  GP_STATUS_NOT_HOMED = 4,       /* MOVE before the axis was homed */
  GP_STATUS_BUSY = 5,            /* a motion or homing is in progress */
  GP_STATUS_FAULT_ACTIVE = 6,    /* refused until CLEAR_FAULT */
  GP_STATUS_OUT_OF_LIMITS = 7,   /* MOVE target outside the soft limits; bad_field names it */
  GP_STATUS_NOT_SUPPORTED = 8,   /* known command, not available on this board */
  GP_STATUS_INTERNAL = 9         /* firmware bug */
} gp_status;

typedef enum gp_rig_state {
  GP_STATE_UNHOMED = 0, /* powered, idle, at least one axis not homed */
  GP_STATE_HOMING = 1,
  GP_STATE_READY = 2,   /* all axes homed, idle */
  GP_STATE_MOVING = 3,
  GP_STATE_SETTLING = 4, /* motion done, waiting for the encoders to stay in the settle window */
  GP_STATE_FAULT = 5,    /* motors disabled until CLEAR_FAULT */
  GP_STATE_TRIGGERING = 6 /* since 1.1: a trigger pulse or its exposure confirmation is pending */
} gp_rig_state;

typedef enum gp_fault_cause {
  GP_FAULT_NONE = 0,
  GP_FAULT_FOLLOWING_ERROR = 1, /* encoder disagrees with the commanded position */
  GP_FAULT_LIMIT_SWITCH = 2,
  GP_FAULT_ENCODER = 3,          /* index missing or encoder signal lost */
  GP_FAULT_SETTLE_TIMEOUT = 4,
  GP_FAULT_HEARTBEAT_LOST = 5,   /* host silent longer than heartbeat_timeout_ms while moving */
  GP_FAULT_DRIVER = 6,           /* motor driver reported an error */
  GP_FAULT_EMERGENCY_STOP = 7,
  GP_FAULT_STALL = 8,            /* steps issued, the encoder did not follow */
  GP_FAULT_EXPOSURE = 9,         /* trigger sent, exposure-active never confirmed in time */
  GP_FAULT_WATCHDOG_RESET = 10,  /* the MCU came up from a watchdog reset */
  GP_FAULT_TRIGGER_LOST = 11     /* the trigger edge was never seen by the latch */
} gp_fault_cause;

/* Axis flag bits in gp_status_reply.axis_flags[]. */
#define GP_AXIS_HOMED 0x01u
#define GP_AXIS_MOVING 0x02u
#define GP_AXIS_SETTLED 0x04u

/* Capability bits in gp_identify_reply.capabilities. */
#define GP_CAP_HARDWARE_TRIGGER 0x00000001u
#define GP_CAP_INDEX_HOMING 0x00000002u
#define GP_CAP_BOOTLOADER 0x00000004u
#define GP_CAP_EMULATED 0x00000008u /* the emulator, not real hardware */

/* MOVE modes and flags. */
#define GP_MOVE_ABSOLUTE 0u
#define GP_MOVE_RELATIVE 1u
#define GP_MOVE_TRIGGER_WHEN_SETTLED 0x01u

/* Parameter ids for CONFIG_GET/CONFIG_SET: goniocal/protocol/params.h. */

/* ---- payload structs (wire order = member order) ---- */

/* Every response payload starts with these 3 bytes; the body follows only when status == OK. */
typedef struct gp_response_header {
  uint8_t request_seq; /* seq of the command frame this answers */
  uint8_t status;      /* gp_status */
  uint8_t bad_field;   /* 1-based index of the offending request field, 0 = none */
} gp_response_header;

typedef struct gp_link_reset {
  uint32_t nonce; /* chosen by the initiator; LINK_RESET_ACK echoes it */
} gp_link_reset;

typedef struct gp_identify_reply {
  uint8_t protocol_major;
  uint8_t protocol_minor;
  uint8_t axis_count;
  uint32_t capabilities;
  uint32_t message_table_hash;
  uint32_t tick_hz; /* unit of every *_ticks field */
  char firmware_version[GP_TEXT_FIELD_SIZE];
  char build_id[GP_TEXT_FIELD_SIZE];
  uint8_t mcu_id[GP_MCU_ID_SIZE];
  char board_name[GP_TEXT_FIELD_SIZE];
  uint32_t counts_per_rev[GP_AXIS_COUNT];
  int32_t soft_limit_min[GP_AXIS_COUNT];
  int32_t soft_limit_max[GP_AXIS_COUNT];
  uint8_t link_window; /* since 1.1: the MCU's transmit window (SPEC.md 5.3) */
} gp_identify_reply;

typedef struct gp_status_reply {
  uint8_t state;       /* gp_rig_state */
  uint8_t fault_cause; /* gp_fault_cause of the active fault, NONE otherwise */
  uint8_t fault_axis;  /* axis of the active fault or GP_NO_AXIS */
  int32_t commanded[GP_AXIS_COUNT];
  int32_t encoder[GP_AXIS_COUNT];
  uint8_t axis_flags[GP_AXIS_COUNT]; /* GP_AXIS_* bits */
  uint64_t uptime_ticks;
  uint32_t trigger_count;
  uint32_t crc_errors; /* the MCU's link counters (gp_link_counters) */
  uint32_t framing_errors;
  uint32_t retransmits;
  uint32_t duplicates;
  uint32_t out_of_order;
  int32_t target[GP_AXIS_COUNT]; /* since 1.1: each axis' target (SPEC.md 6.5), counts */
  uint32_t version_errors;       /* since 1.1 */
  uint32_t held;                 /* since 1.1: frames not accepted while the MCU's window was full */
  uint32_t rx_overruns;          /* since 1.1: received bytes dropped, the receive ring full */
} gp_status_reply;

typedef struct gp_config_get_request {
  uint16_t param; /* gp_param_id */
} gp_config_get_request;

typedef struct gp_config_set_request {
  uint16_t param;
  int32_t value;
} gp_config_set_request;

typedef struct gp_config_reply {
  uint16_t param;
  int32_t value; /* the value now in effect */
} gp_config_reply;

typedef struct gp_home_request {
  uint8_t axis_mask; /* bit n = axis n; nonzero, subset of GP_AXIS_MASK_ALL */
} gp_home_request;

typedef struct gp_move_request {
  uint8_t axis_mask;
  uint8_t mode;  /* GP_MOVE_ABSOLUTE or GP_MOVE_RELATIVE */
  uint8_t flags; /* GP_MOVE_TRIGGER_WHEN_SETTLED */
  int32_t target[GP_AXIS_COUNT]; /* counts; ignored for axes not in axis_mask */
} gp_move_request;

typedef struct gp_heartbeat {
  uint32_t token; /* echoed by the reply */
} gp_heartbeat;

typedef struct gp_enter_bootloader_request {
  uint32_t magic; /* GP_BOOTLOADER_MAGIC, else BAD_VALUE */
} gp_enter_bootloader_request;

typedef struct gp_homed_event {
  uint8_t axis;
  int32_t index_position; /* where the index was found, in the axis' counts before this homing
                           * (since boot, or since the previous homing's zero); it is 0 after */
} gp_homed_event;

typedef struct gp_settled_event {
  int32_t encoder[GP_AXIS_COUNT];
  uint32_t settle_time_ticks; /* end of motion to settled */
} gp_settled_event;

typedef struct gp_triggered_event {
  uint32_t trigger_count; /* 1 for the first trigger since boot */
  int32_t encoder[GP_AXIS_COUNT]; /* latched at the trigger edge */
  uint32_t settle_time_ticks;     /* 0 for TRIGGER commands */
  uint64_t timestamp_ticks;       /* MCU time of the trigger edge */
} gp_triggered_event;

typedef struct gp_fault_event {
  uint8_t cause; /* gp_fault_cause */
  uint8_t axis;  /* or GP_NO_AXIS */
  int32_t encoder[GP_AXIS_COUNT];
} gp_fault_event;

/* ---- the message table ---- */

typedef enum gp_field_kind { GP_U8, GP_U16, GP_U32, GP_I32, GP_U64, GP_TEXT, GP_BYTES } gp_field_kind;

typedef struct gp_field {
  const char* name;
  gp_field_kind kind;
  uint8_t count;  /* array length for numbers, byte length for GP_TEXT/GP_BYTES */
  uint16_t offset; /* offsetof in the C struct */
  const char* unit;
  uint8_t since_minor; /* the minor protocol version that appended it (0: in 1.0) */
} gp_field;

/* A payload layout: a C struct and its wire fields. */
typedef struct gp_layout {
  const char* name;
  const gp_field* fields;
  uint8_t field_count;
  uint16_t struct_size;
} gp_layout;

typedef enum gp_message_kind { GP_KIND_LINK, GP_KIND_COMMAND, GP_KIND_EVENT } gp_message_kind;

typedef struct gp_message_desc {
  uint8_t type;
  const char* name;
  gp_message_kind kind;
  const gp_layout* request; /* command request / event / link payload; NULL = empty */
  const gp_layout* reply;   /* command reply body; NULL = empty */
  const char* summary;
  /* Commands: 1 when executing it twice has the effect of once (a query), so a host may send
   * it again after a link loss left its reply unknown; 0 for commands that act. */
  uint8_t idempotent;
  const char* reply_name; /* commands: "IDENTIFY reply"; NULL otherwise */
} gp_message_desc;

extern const gp_message_desc gp_message_table[];
extern const size_t gp_message_table_size;
extern const gp_layout gp_response_header_layout;
extern const gp_layout gp_link_reset_layout;
extern const gp_layout gp_identify_reply_layout;
extern const gp_layout gp_status_reply_layout;
extern const gp_layout gp_config_get_request_layout;
extern const gp_layout gp_config_set_request_layout;
extern const gp_layout gp_config_reply_layout;
extern const gp_layout gp_home_request_layout;
extern const gp_layout gp_move_request_layout;
extern const gp_layout gp_heartbeat_layout;
extern const gp_layout gp_enter_bootloader_request_layout;
extern const gp_layout gp_homed_event_layout;
extern const gp_layout gp_settled_event_layout;
extern const gp_layout gp_triggered_event_layout;
extern const gp_layout gp_fault_event_layout;

const gp_message_desc* gp_find_message(uint8_t type); /* NULL when unknown (responses too) */
const char* gp_message_name(uint8_t type);            /* "IDENTIFY", "IDENTIFY reply", "0x5A" */
const char* gp_status_name(uint8_t status);
const char* gp_fault_name(uint8_t cause);
const char* gp_state_name(uint8_t state);
size_t gp_field_wire_size(const gp_field* field);
size_t gp_layout_wire_size(const gp_layout* layout); /* 0 for NULL */

/* CRC-32 over a canonical text of the table (types, names, field kinds and counts): equal
 * hashes mean both sides compiled the same message table. */
uint32_t gp_message_table_hash(void);

/* Generic codec. gp_encode writes layout->wire_size bytes (0 if cap is too small).
 * gp_decode needs at least wire_size bytes and ignores extra bytes (appended by a newer minor
 * version); returns GP_STATUS_OK or GP_STATUS_BAD_LENGTH. A NULL layout is the empty payload. */
size_t gp_encode(const gp_layout* layout, const void* value, uint8_t* out, size_t cap);
gp_status gp_decode(const gp_layout* layout, const uint8_t* in, size_t len, void* value);
/* Decoding what a peer of minor version `minor` sent (SPEC.md 7): the fields appended after it
 * may be missing. Needs the fields of that minor version (else BAD_LENGTH); decodes every field
 * that is there in full and zeroes the rest; *fields_decoded (may be NULL) gets their number. */
size_t gp_layout_wire_size_for_minor(const gp_layout* layout, uint8_t minor);
gp_status gp_decode_for_minor(const gp_layout* layout, uint8_t minor, const uint8_t* in, size_t len,
                              void* value, uint8_t* fields_decoded);

/* Response helpers: header then body (body ignored unless status is OK). */
size_t gp_encode_response(const gp_response_header* header, const gp_layout* body_layout,
                          const void* body, uint8_t* out, size_t cap);
/* Splits a response: fills *header, and *body when status is OK and body_layout is given. */
gp_status gp_decode_response(const uint8_t* in, size_t len, gp_response_header* header,
                             const gp_layout* body_layout, void* body);

#ifdef __cplusplus
}

/* The payload struct of each layout, for C++ code that decodes by the message table's layout
 * (e.g. an event into a std::variant of the event structs). C++ linkage even when this header is
 * included inside an extern "C" block. */
extern "C++" {
template <typename T> const gp_layout& gp_layout_of();
#define GP_LAYOUT_OF(T) \
  template <> inline const gp_layout& gp_layout_of<T>() { return T##_layout; }
GP_LAYOUT_OF(gp_response_header)
GP_LAYOUT_OF(gp_link_reset)
GP_LAYOUT_OF(gp_identify_reply)
GP_LAYOUT_OF(gp_status_reply)
GP_LAYOUT_OF(gp_config_get_request)
GP_LAYOUT_OF(gp_config_set_request)
GP_LAYOUT_OF(gp_config_reply)
GP_LAYOUT_OF(gp_home_request)
GP_LAYOUT_OF(gp_move_request)
GP_LAYOUT_OF(gp_heartbeat)
GP_LAYOUT_OF(gp_enter_bootloader_request)
GP_LAYOUT_OF(gp_homed_event)
GP_LAYOUT_OF(gp_settled_event)
GP_LAYOUT_OF(gp_triggered_event)
GP_LAYOUT_OF(gp_fault_event)
#undef GP_LAYOUT_OF
}
#endif

#endif
