/* libFuzzer target: the firmware's command dispatcher on the simulated board, driven by a host
 * link endpoint, so every command arrives in a valid frame (right COBS, CRC and sequence) and
 * only the message ids, payloads, their order, the time between them and the safety inputs are
 * the fuzzer's.
 *
 * Input: a sequence of records, each starting with one byte k:
 *   k < 0x40          a command from the message table (k % count), then a length byte L and
 *                     L % 33 payload bytes
 *   0x40 <= k < 0x60  run the virtual clock for (next byte + 1) ms
 *   0x60 <= k < 0x70  toggle the E-stop input
 *   0x70 <= k < 0x80  toggle the driver-fault input of axis k & 1
 *   k >= 0x80         any message type but the link layer's (next byte), then L and L % 129
 *                     payload bytes
 *
 * Invariants checked at every delivery and at the end:
 *   - every delivered message gets exactly one answer, of its type | RESPONSE, carrying its seq,
 *     with a known status; responses reach the host in the order of the commands;
 *   - unknown types in the command range (0x10..0x3F) are answered UNKNOWN_MESSAGE; a reliable
 *     frame of any other type (an event's, a reply's, a reserved one) gets no answer at all, so
 *     no reply type can be mistaken for a real one (SPEC.md 6.1);
 *   - an accepted MOVE never commands a target outside the soft limits in force;
 *   - a refused MOVE, HOME or CONFIG_SET changes neither the targets nor the configuration;
 *   - the firmware's transmit window never overflows, and at the end every command was
 *     answered (the link drains within a bounded virtual time).
 *
 * FUZZ_TRACE=1 in the environment prints every command's answer (to see why a replayed input
 * was refused).
 *
 * The firmware instance here is wired like firmware.c's rig_firmware_poll (core poll, link
 * receive, link poll, events), minus the serial rings, so the checks can see the core. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board.h"
#include "firmware_internal.h"
#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

#define BYTE_QUEUE 8192u
#define HOST_WINDOW 8u
#define MAX_VIRTUAL_MS 6000u /* per input: keeps one execution short */
static const double kStepsPerRev = 200.0 * 32.0 * 180.0;

typedef struct byte_queue {
  uint8_t bytes[BYTE_QUEUE];
  size_t len;
} byte_queue;

static sim_board board;
static rig_firmware fw;
static gp_link host;
static gp_tx_slot host_slots[HOST_WINDOW];
static byte_queue to_mcu, to_host;
static struct {
  uint8_t seq, type;
} pending[256];
static size_t pending_head, pending_count;
static uint32_t virtual_ms;
static bool trace;

static const uint8_t kCommands[] = {
    GP_MSG_IDENTIFY, GP_MSG_GET_STATUS, GP_MSG_CONFIG_GET, GP_MSG_CONFIG_SET,
    GP_MSG_HOME,     GP_MSG_MOVE,       GP_MSG_STOP,       GP_MSG_TRIGGER,
    GP_MSG_CLEAR_FAULT, GP_MSG_HEARTBEAT, GP_MSG_ENTER_BOOTLOADER};

static void push(byte_queue* q, const uint8_t* bytes, size_t len) {
  if (len > BYTE_QUEUE - q->len) abort(); /* the pump drains far faster than this fills */
  memcpy(q->bytes + q->len, bytes, len);
  q->len += len;
}

static void host_tx(void* user, const uint8_t* bytes, size_t len) {
  (void)user;
  push(&to_mcu, bytes, len);
}

static void mcu_tx(void* user, const uint8_t* bytes, size_t len) {
  (void)user;
  push(&to_host, bytes, len);
}

/* The answer the dispatcher just queued: the newest slot of the firmware's window. */
static const gp_tx_slot* newest_mcu_frame(void) {
  const gp_link* l = &fw.link;
  return &l->config.tx_slots[(l->tx_first + l->tx_count - 1u) % l->config.tx_slot_count];
}

static bool targets_within_soft_limits(uint8_t mask) {
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    if (!(mask & (1u << axis))) continue;
    const int32_t t = fw.core.axis[axis].target;
    if (t < fw.core.config.axis[axis].soft_limit_min || t > fw.core.config.axis[axis].soft_limit_max)
      return false;
  }
  return true;
}

static void checked_deliver(void* user, uint8_t type, uint8_t seq, const uint8_t* payload,
                            size_t len) {
  const uint8_t in_flight = gp_link_in_flight(&fw.link);
  rig_config config_before = fw.core.config;
  int32_t targets_before[RIG_AXIS_COUNT];
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) targets_before[axis] = fw.core.axis[axis].target;
  const uint8_t homing_before = fw.core.homing_mask;

  rig_dispatch_deliver(user, type, seq, payload, len);

  if (type < GP_MSG_COMMAND_FIRST || type > GP_MSG_COMMAND_LAST) {
    if (gp_link_in_flight(&fw.link) != in_flight) abort(); /* not a command: never answered */
    return;
  }
  /* Exactly one answer, of the right type, for this seq, with a known status. */
  if (gp_link_in_flight(&fw.link) != in_flight + 1u) abort();
  const gp_tx_slot* answer = newest_mcu_frame();
  if (answer->type != (uint8_t)(type | GP_RESPONSE_BIT) || answer->length < 3) abort();
  if (answer->payload[0] != seq || answer->payload[1] > GP_STATUS_INTERNAL) abort();
  if (answer->payload[1] == GP_STATUS_INTERNAL) abort(); /* the firmware says it has a bug */
  const uint8_t status = answer->payload[1];
  if (trace)
    fprintf(stderr, "t=%u ms %s (%zu bytes) -> %s bad_field %u; homed %u%u homing %u fault %u\n",
            rig_firmware_now_ms(&fw), gp_message_name(type), len, gp_status_name(status),
            answer->payload[2], fw.core.axis[0].homed, fw.core.axis[1].homed, fw.core.homing_mask,
            fw.core.fault);
  const gp_message_desc* desc = gp_find_message(type);
  if ((desc == NULL || desc->kind != GP_KIND_COMMAND) && status != GP_STATUS_UNKNOWN_MESSAGE) abort();
  if (status != GP_STATUS_OK && answer->length != 3) abort(); /* a refusal carries no body */

  if (type == GP_MSG_MOVE && status == GP_STATUS_OK && !targets_within_soft_limits(payload[0]))
    abort();
  const bool refused = status != GP_STATUS_OK;
  if (refused && (type == GP_MSG_MOVE || type == GP_MSG_HOME || type == GP_MSG_CONFIG_SET)) {
    if (memcmp(&config_before, &fw.core.config, sizeof config_before) != 0) abort();
    for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
      if (fw.core.axis[axis].target != targets_before[axis]) abort();
    }
    if (fw.core.homing_mask != homing_before) abort();
  }
}

static void host_deliver(void* user, uint8_t type, uint8_t seq, const uint8_t* payload,
                         size_t len) {
  (void)user;
  (void)seq;
  if (!(type & GP_RESPONSE_BIT)) return; /* an event */
  /* Responses arrive in command order, each answering the oldest unanswered command. */
  if (pending_count == 0 || len < 3) abort();
  if (payload[0] != pending[pending_head].seq || type != (pending[pending_head].type | GP_RESPONSE_BIT))
    abort();
  pending_head = (pending_head + 1u) % 256u;
  pending_count--;
}

static uint32_t now_ms(void) { return (uint32_t)(board.now / 1000u); }

static void pump(void) {
  while (to_mcu.len > 0 || to_host.len > 0) {
    uint8_t chunk[BYTE_QUEUE];
    if (to_mcu.len > 0) {
      const size_t n = to_mcu.len;
      memcpy(chunk, to_mcu.bytes, n);
      to_mcu.len = 0;
      gp_link_receive(&fw.link, chunk, n, rig_firmware_now_ms(&fw));
    }
    if (to_host.len > 0) {
      const size_t n = to_host.len;
      memcpy(chunk, to_host.bytes, n);
      to_host.len = 0;
      gp_link_receive(&host, chunk, n, now_ms());
    }
  }
}

static void poll(void* user) {
  (void)user;
  rig_core_poll(&fw.core, board.port.ticks_now(board.port.ctx));
  pump();
  gp_link_poll(&fw.link, rig_firmware_now_ms(&fw));
  rig_dispatch_events(&fw);
  gp_link_poll(&host, now_ms());
  pump();
  if (gp_link_in_flight(&fw.link) > RIG_LINK_WINDOW) abort();
}

static void run_ms(uint32_t ms) {
  if (virtual_ms >= MAX_VIRTUAL_MS) return;
  if (ms > MAX_VIRTUAL_MS - virtual_ms) ms = MAX_VIRTUAL_MS - virtual_ms;
  virtual_ms += ms;
  sim_board_run(&board, (uint64_t)ms * 1000u, poll, NULL, 200);
}

static void start(void) {
  sim_axis_params params[RIG_AXIS_COUNT];
  for (int axis = 0; axis < (int)RIG_AXIS_COUNT; ++axis) {
    sim_axis_params_default(&params[axis], axis);
    /* A coarser, well-damped table with its index near the start angle (the firmware is told
     * the same step count below, as a host would over the protocol): homing both axes takes
     * under a virtual second instead of several, so a few virtual seconds per input reach
     * moves, triggers and faults. */
    params[axis].steps_per_rev = kStepsPerRev;
    params[axis].index_deg = params[axis].start_deg + 0.05;
    params[axis].damping_ratio = 0.7;
  }
  memset(&board, 0, sizeof board);
  sim_board_init(&board, params);
  sim_board_attach_core(&board, &fw.core);

  memset(&fw, 0, sizeof fw);
  rig_core_init(&fw.core, &board.port);
  for (uint8_t axis = 0; axis < RIG_AXIS_COUNT; ++axis) {
    const char* why = NULL;
    if (rig_core_config_set(&fw.core, RIG_CONFIG_SETTLE_WINDOW, axis, 4, &why) != RIG_CONFIG_OK ||
        rig_core_config_set(&fw.core, RIG_CONFIG_STEPS_PER_REV, axis, (int32_t)kStepsPerRev, &why) != RIG_CONFIG_OK ||
        rig_core_config_set(&fw.core, RIG_CONFIG_HOME_SPEED, axis, 48000, &why) != RIG_CONFIG_OK) {
      fprintf(stderr, "fuzz set-up: config refused: %s\n", why ? why : "?");
      abort();
    }
  }
  gp_link_config config;
  memset(&config, 0, sizeof config);
  config.tx = mcu_tx;
  config.deliver = checked_deliver;
  config.user = &fw;
  config.tx_slots = fw.tx_slots;
  config.tx_slot_count = RIG_LINK_WINDOW;
  config.max_retransmits = 0;
  config.hold_when_window_full = 1;
  gp_link_init(&fw.link, &config);

  memset(&config, 0, sizeof config);
  config.tx = host_tx;
  config.deliver = host_deliver;
  config.tx_slots = host_slots;
  config.tx_slot_count = HOST_WINDOW;
  gp_link_init(&host, &config);
  to_mcu.len = to_host.len = 0;
  pending_head = pending_count = 0;
  virtual_ms = 0;
  gp_link_connect(&host, 0x600dcafeu, now_ms());
  for (int i = 0; i < 100 && gp_link_get_state(&host) != GP_LINK_UP; ++i) run_ms(1);
  if (gp_link_get_state(&host) != GP_LINK_UP) abort();
}

static void send_command(uint8_t type, const uint8_t* payload, size_t len) {
  /* Wait for room in the host's window as a real host would (bounded by the virtual budget). */
  for (int i = 0; i < 200 && gp_link_in_flight(&host) >= HOST_WINDOW; ++i) run_ms(1);
  uint8_t seq = 0;
  if (gp_link_send(&host, type, payload, len, now_ms(), &seq) != GP_SEND_OK) return;
  if (type < GP_MSG_COMMAND_FIRST || type > GP_MSG_COMMAND_LAST) {
    pump(); /* acknowledged, never answered */
    return;
  }
  if (pending_count == 256) abort();
  pending[(pending_head + pending_count) % 256u].seq = seq;
  pending[(pending_head + pending_count) % 256u].type = type;
  pending_count++;
  pump();
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  trace = getenv("FUZZ_TRACE") != NULL;
  start();
  size_t at = 0;
  while (at < size) {
    const uint8_t k = data[at++];
    if (k < 0x40 || k >= 0x80) {
      uint8_t type = kCommands[k % sizeof kCommands];
      if (k >= 0x80) {
        if (at >= size) break;
        type = data[at++];
      }
      if (at >= size) break;
      size_t len = data[at++] % (k >= 0x80 ? GP_MAX_PAYLOAD + 1u : 33u);
      if (len > size - at) len = size - at;
      /* ACK, LINK_RESET and LINK_RESET_ACK belong to the link layer (the protocol_decoder
       * target fuzzes them); sent as reliable messages they restart the session. */
      const gp_message_desc* desc = gp_find_message(type);
      if (desc == NULL || desc->kind != GP_KIND_LINK) send_command(type, data + at, len);
      at += len;
    } else if (k < 0x60) {
      if (at >= size) break;
      run_ms(data[at++] + 1u);
    } else if (k < 0x70) {
      sim_board_set_estop(&board, !board.estop);
    } else {
      const uint8_t axis = k & 1u;
      sim_board_set_driver_fault(&board, axis, !board.driver_fault[axis]);
    }
  }
  /* Every command is answered: let the link drain (retransmissions included). */
  virtual_ms = 0;
  for (int i = 0; i < 400 && pending_count > 0; ++i) run_ms(5);
  if (pending_count != 0) abort();
  return 0;
}
