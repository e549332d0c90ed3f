/* The reliable link endpoint: session reset handshake, cumulative acks, go-back-N
 * retransmission, duplicate suppression. State machine:
 *   IDLE --connect--> CONNECTING --RESET_ACK(own nonce)--> UP --retries exhausted--> FAILED
 *   any state --peer LINK_RESET (new nonce)--> UP       FAILED/UP --connect--> CONNECTING */
#include "goniocal/protocol/link.h"

#include <string.h>

#include "goniocal/protocol/messages.h"

#define SEQ_HALF_SPACE 128u

static uint32_t retransmit_timeout(const gp_link* link) {
  return link->config.retransmit_timeout_ms != 0 ? link->config.retransmit_timeout_ms
                                                 : GP_LINK_DEFAULT_RETRANSMIT_MS;
}

static void set_state(gp_link* link, gp_link_state state) {
  if (link->state == state) return;
  link->state = state;
  if (link->config.on_state != NULL) link->config.on_state(link->config.user, state);
}

static void transmit(gp_link* link, uint8_t type, uint8_t seq, uint8_t flags,
                     const uint8_t* payload, size_t len) {
  uint8_t encoded[GP_MAX_ENCODED_FRAME];
  gp_header header;
  header.version = GP_PROTOCOL_VERSION_MAJOR;
  header.seq = seq;
  header.ack = link->rx_expected;
  header.type = type;
  header.flags = flags;
  size_t n = gp_frame_encode(&header, payload, len, encoded, sizeof encoded);
  if (n == 0) return; /* cannot happen: lengths are checked before */
  link->ack_pending = 0;
  ++link->counters.frames_sent;
  link->config.tx(link->config.user, encoded, n);
}

static void transmit_reset(gp_link* link, uint8_t type, uint32_t nonce) {
  uint8_t payload[4];
  gp_put_u32(payload, nonce);
  transmit(link, type, 0, 0, payload, sizeof payload);
}

static gp_tx_slot* slot_at(gp_link* link, uint8_t offset) {
  return &link->config.tx_slots[(link->tx_first + offset) % link->config.tx_slot_count];
}

static void transmit_slot(gp_link* link, const gp_tx_slot* slot) {
  transmit(link, slot->type, slot->seq, GP_FLAG_RELIABLE, slot->payload, slot->length);
}

static void start_session(gp_link* link) {
  link->tx_next_seq = 0;
  link->tx_first = 0;
  link->tx_count = 0;
  link->rx_expected = 0;
  link->ack_pending = 0;
  link->retries = 0;
  ++link->counters.resets;
}

void gp_link_init(gp_link* link, const gp_link_config* config) {
  memset(link, 0, sizeof *link);
  link->config = *config;
  if (link->config.tx_slot_count > GP_LINK_MAX_WINDOW) link->config.tx_slot_count = GP_LINK_MAX_WINDOW;
  gp_decoder_init(&link->decoder);
  link->state = GP_LINK_IDLE;
}

void gp_link_connect(gp_link* link, uint32_t nonce, uint32_t now_ms) {
  start_session(link);
  link->own_nonce = nonce;
  link->last_send_ms = now_ms;
  set_state(link, GP_LINK_CONNECTING);
  transmit_reset(link, GP_MSG_LINK_RESET, nonce);
}

gp_send_result gp_link_send(gp_link* link, uint8_t type, const uint8_t* payload, size_t len,
                            uint32_t now_ms, uint8_t* seq_out) {
  if (len > GP_MAX_PAYLOAD) return GP_SEND_TOO_LONG;
  if (link->state != GP_LINK_UP) return GP_SEND_NOT_UP;
  if (link->tx_count >= link->config.tx_slot_count) return GP_SEND_WINDOW_FULL;
  gp_tx_slot* slot = slot_at(link, link->tx_count);
  slot->type = type;
  slot->seq = link->tx_next_seq++;
  slot->length = (uint8_t)len;
  if (len > 0) memcpy(slot->payload, payload, len);
  if (link->tx_count == 0) {
    /* The retransmit timer runs for the oldest frame only. */
    link->last_send_ms = now_ms;
    link->retries = 0;
  }
  ++link->tx_count;
  if (seq_out != NULL) *seq_out = slot->seq;
  transmit_slot(link, slot);
  return GP_SEND_OK;
}

/* The peer's cumulative ack: every frame before seq `ack` arrived. */
static void handle_ack(gp_link* link, uint8_t ack, uint32_t now_ms) {
  if (link->tx_count == 0) return;
  uint8_t acked = (uint8_t)(ack - slot_at(link, 0)->seq);
  if (acked == 0 || acked > link->tx_count) return; /* nothing new, or stale */
  link->tx_first = (uint8_t)((link->tx_first + acked) % link->config.tx_slot_count);
  link->tx_count = (uint8_t)(link->tx_count - acked);
  link->retries = 0;
  link->last_send_ms = now_ms;
}

static void handle_reset(gp_link* link, const gp_frame* frame) {
  if (frame->payload_len < 4) return;
  uint32_t nonce = gp_get_u32(frame->payload);
  if (frame->header.type == GP_MSG_LINK_RESET_ACK) {
    if (link->state == GP_LINK_CONNECTING && nonce == link->own_nonce) {
      link->retries = 0;
      set_state(link, GP_LINK_UP);
    }
    return;
  }
  /* A retransmitted LINK_RESET of the session we are in must not restart it again. */
  int same_session = link->state == GP_LINK_UP && link->peer_nonce_valid && nonce == link->peer_nonce;
  if (!same_session) {
    start_session(link);
    link->peer_nonce = nonce;
    link->peer_nonce_valid = 1;
    set_state(link, GP_LINK_UP);
  }
  transmit_reset(link, GP_MSG_LINK_RESET_ACK, nonce);
}

static void handle_frame(gp_link* link, const gp_frame* frame, uint32_t now_ms) {
  uint8_t type = frame->header.type;
  ++link->counters.frames_received;
  if (type == GP_MSG_LINK_RESET || type == GP_MSG_LINK_RESET_ACK) {
    handle_reset(link, frame);
    return;
  }
  if (link->state != GP_LINK_UP) return; /* no session: the peer will time out and reconnect */
  handle_ack(link, frame->header.ack, now_ms);
  if ((frame->header.flags & GP_FLAG_RELIABLE) == 0) return;
  uint8_t behind = (uint8_t)(link->rx_expected - frame->header.seq);
  link->ack_pending = 1;
  if (behind == 0 && link->config.hold_when_window_full &&
      link->tx_count >= link->config.tx_slot_count) {
    ++link->counters.held; /* not acknowledged: the peer sends it again */
  } else if (behind == 0) {
    ++link->rx_expected;
    link->config.deliver(link->config.user, type, frame->header.seq, frame->payload,
                         frame->payload_len);
  } else if (behind < SEQ_HALF_SPACE) {
    ++link->counters.duplicates;
  } else {
    ++link->counters.out_of_order;
  }
  /* The deliver callback may have answered (and so acknowledged) already. */
  if (link->ack_pending && link->state == GP_LINK_UP) {
    transmit(link, GP_MSG_ACK, link->tx_next_seq, 0, NULL, 0);
  }
}

void gp_link_receive(gp_link* link, const uint8_t* bytes, size_t len, uint32_t now_ms) {
  for (size_t i = 0; i < len; ++i) {
    gp_frame frame;
    gp_frame_error error = GP_FRAME_OK;
    gp_decode_result result = gp_decoder_feed(&link->decoder, bytes[i], &frame, &error);
    if (result == GP_DECODE_FRAME) {
      handle_frame(link, &frame, now_ms);
    } else if (result == GP_DECODE_ERROR) {
      if (error == GP_FRAME_BAD_CRC) {
        ++link->counters.crc_errors;
      } else if (error == GP_FRAME_BAD_VERSION) {
        ++link->counters.version_errors;
        link->last_bad_version = frame.header.version;
      } else {
        ++link->counters.framing_errors;
      }
    }
  }
}

void gp_link_poll(gp_link* link, uint32_t now_ms) {
  int waiting = (link->state == GP_LINK_CONNECTING) ||
                (link->state == GP_LINK_UP && link->tx_count > 0);
  if (!waiting || (uint32_t)(now_ms - link->last_send_ms) < retransmit_timeout(link)) return;
  if (link->config.max_retransmits != 0 && link->retries >= link->config.max_retransmits) {
    set_state(link, GP_LINK_FAILED);
    return;
  }
  ++link->retries;
  link->last_send_ms = now_ms;
  if (link->state == GP_LINK_CONNECTING) {
    transmit_reset(link, GP_MSG_LINK_RESET, link->own_nonce);
    return;
  }
  for (uint8_t i = 0; i < link->tx_count; ++i) {
    ++link->counters.retransmits;
    transmit_slot(link, slot_at(link, i));
  }
}

gp_link_state gp_link_get_state(const gp_link* link) { return link->state; }

const char* gp_link_state_name(gp_link_state state) {
  switch (state) {
    case GP_LINK_IDLE: return "idle";
    case GP_LINK_CONNECTING: return "connecting";
    case GP_LINK_UP: return "up";
    case GP_LINK_FAILED: return "failed";
  }
  return "unknown";
}

const gp_link_counters* gp_link_get_counters(const gp_link* link) { return &link->counters; }

uint8_t gp_link_in_flight(const gp_link* link) { return link->tx_count; }
