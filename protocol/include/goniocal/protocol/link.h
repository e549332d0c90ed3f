/* goniocal wire protocol, layer 2: the reliable link endpoint (SPEC.md section 5).
 *
 * One gp_link per end of a serial line. No heap, no globals: the caller owns the struct and the
 * transmit window (an array of gp_tx_slot), passes the current time in milliseconds to every
 * call, and receives bytes to transmit through config.tx and delivered messages through
 * config.deliver. Every command, response and event frame is sent reliably: it stays in the
 * window until the peer's cumulative ack covers it and is retransmitted (go-back-N) every
 * retransmit_timeout_ms; the receiver delivers each sequence number once, in order.
 * Not thread-safe: call it from one thread (or lock around it). */
#ifndef GONIOCAL_PROTOCOL_LINK_H
#define GONIOCAL_PROTOCOL_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "goniocal/protocol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GP_LINK_MAX_WINDOW 64u /* < half the 8-bit sequence space */
#define GP_LINK_DEFAULT_RETRANSMIT_MS 50u
#define GP_LINK_DEFAULT_MAX_RETRANSMITS 20u

typedef enum gp_link_state {
  GP_LINK_IDLE = 0,   /* no session: only a peer's LINK_RESET is accepted */
  GP_LINK_CONNECTING, /* LINK_RESET sent, waiting for LINK_RESET_ACK */
  GP_LINK_UP,         /* session established: reliable frames flow */
  GP_LINK_FAILED      /* a frame exhausted its retransmits; reconnect with gp_link_connect */
} gp_link_state;

typedef enum gp_send_result {
  GP_SEND_OK = 0,
  GP_SEND_NOT_UP,      /* no session (state is not GP_LINK_UP) */
  GP_SEND_WINDOW_FULL, /* tx_slot_count frames await acknowledgement */
  GP_SEND_TOO_LONG     /* payload longer than GP_MAX_PAYLOAD */
} gp_send_result;

typedef struct gp_link_counters {
  uint32_t frames_received; /* frames with a good CRC */
  uint32_t frames_sent;     /* including retransmissions and acks */
  uint32_t crc_errors;
  uint32_t framing_errors; /* garbage runs discarded while resynchronising */
  uint32_t version_errors; /* frames with another protocol major version */
  uint32_t retransmits;    /* frames sent again */
  uint32_t duplicates;     /* reliable frames received again (acked, not delivered) */
  uint32_t out_of_order;   /* reliable frames ahead of the expected seq (dropped) */
  uint32_t resets;         /* sessions started by either side */
  uint32_t held;           /* reliable frames not accepted because our window was full */
} gp_link_counters;

/* One entry of the transmit window. */
typedef struct gp_tx_slot {
  uint8_t type;
  uint8_t seq;
  uint8_t length;
  uint8_t payload[GP_MAX_PAYLOAD];
} gp_tx_slot;

/* Writes bytes to the line; must accept all of them (queue internally if needed). */
typedef void (*gp_link_tx_fn)(void* user, const uint8_t* bytes, size_t len);
/* Receives each reliable message exactly once, in order. payload is valid during the call only.
 * The callback may call gp_link_send (a response then carries the acknowledgement). */
typedef void (*gp_link_deliver_fn)(void* user, uint8_t type, uint8_t seq, const uint8_t* payload,
                                   size_t len);
/* Optional: told about every state change. */
typedef void (*gp_link_state_fn)(void* user, gp_link_state state);

typedef struct gp_link_config {
  gp_link_tx_fn tx;
  gp_link_deliver_fn deliver;
  gp_link_state_fn on_state; /* may be NULL */
  void* user;
  gp_tx_slot* tx_slots;   /* the window; 1..GP_LINK_MAX_WINDOW slots, owned by the caller */
  uint8_t tx_slot_count;
  uint32_t retransmit_timeout_ms; /* 0 = GP_LINK_DEFAULT_RETRANSMIT_MS */
  uint8_t max_retransmits;        /* per frame, then GP_LINK_FAILED; 0 = retry forever */
  /* Nonzero: accept (deliver and ack) a new reliable frame only while our own window has a
   * free slot, so every delivered command can be answered at once; the peer retransmits the
   * frame later. Set it on the answering side (the MCU) only: if both sides held, two full
   * windows could wait for each other forever. */
  uint8_t hold_when_window_full;
} gp_link_config;

typedef struct gp_link {
  gp_link_config config;
  gp_decoder decoder;
  gp_link_state state;
  uint8_t tx_next_seq; /* seq of the next new reliable frame */
  uint8_t tx_first;    /* ring index of the oldest unacknowledged slot */
  uint8_t tx_count;    /* unacknowledged frames in the window */
  uint8_t rx_expected; /* next seq expected from the peer; sent as our ack */
  uint8_t ack_pending;
  uint8_t retries;     /* retransmissions of the oldest frame (or of LINK_RESET) */
  uint8_t peer_nonce_valid;
  uint8_t last_bad_version; /* header version of the last frame refused for its version */
  uint32_t own_nonce;  /* nonce of our LINK_RESET while connecting */
  uint32_t peer_nonce; /* nonce of the peer's LINK_RESET this session came from */
  uint32_t last_send_ms;
  gp_link_counters counters;
} gp_link;

void gp_link_init(gp_link* link, const gp_link_config* config);
/* Starts a new session: empties the window, restarts sequence numbers, sends LINK_RESET with
 * nonce (pick a new value per connect, e.g. from a counter and the time) and resends it every
 * retransmit timeout until LINK_RESET_ACK arrives. */
void gp_link_connect(gp_link* link, uint32_t nonce, uint32_t now_ms);
/* Queues and transmits one reliable message. *seq_out (may be NULL) gets its sequence number. */
gp_send_result gp_link_send(gp_link* link, uint8_t type, const uint8_t* payload, size_t len,
                            uint32_t now_ms, uint8_t* seq_out);
/* Feeds received bytes; delivers messages and acks through the callbacks. */
void gp_link_receive(gp_link* link, const uint8_t* bytes, size_t len, uint32_t now_ms);
/* Retransmits on timeout; call at least every retransmit timeout (more often is harmless). */
void gp_link_poll(gp_link* link, uint32_t now_ms);

gp_link_state gp_link_get_state(const gp_link* link);
const char* gp_link_state_name(gp_link_state state);
const gp_link_counters* gp_link_get_counters(const gp_link* link);
uint8_t gp_link_in_flight(const gp_link* link); /* frames awaiting acknowledgement */

#ifdef __cplusplus
}
#endif

#endif
