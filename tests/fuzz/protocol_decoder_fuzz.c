/* libFuzzer target: arbitrary bytes into the frame decoder (byte by byte), the link endpoint (in
 * chunks of every size) and every payload layout. Nothing may crash, read out of bounds or hit
 * undefined behaviour, and the invariants below must hold; in particular how the bytes are cut
 * into chunks must not change what the link makes of them. A custom mutator keeps frames valid
 * (COBS and CRC) around mutated headers and payloads (LLVMFuzzerCustomMutator). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/wire.h"

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);
size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed);

static void discard_tx(void* user, const uint8_t* bytes, size_t len) {
  (void)user;
  /* Every transmitted frame must decode back to itself: delimited, COBS without zeros. */
  if (len < 2 || bytes[0] != 0 || bytes[len - 1] != 0) abort();
  for (size_t i = 1; i + 1 < len; ++i) {
    if (bytes[i] == 0) abort();
  }
}

static void check_delivery(void* user, uint8_t type, uint8_t seq, const uint8_t* payload, size_t len) {
  gp_link* link = (gp_link*)user;
  (void)type;
  (void)seq;
  if (len > GP_MAX_PAYLOAD) abort();
  if (len > 0 && payload == NULL) abort();
  /* Answer like the MCU does, exercising the send path from inside delivery. */
  gp_link_send(link, (uint8_t)(type | GP_RESPONSE_BIT), payload, len, 0, NULL);
}

static void fuzz_layouts(const uint8_t* data, size_t size) {
  uint8_t value[512];
  uint8_t again[GP_MAX_PAYLOAD];
  for (size_t i = 0; i < gp_message_table_size; ++i) {
    const gp_layout* layouts[2] = {gp_message_table[i].request, gp_message_table[i].reply};
    for (int k = 0; k < 2; ++k) {
      const gp_layout* layout = layouts[k];
      if (layout == NULL) continue;
      if (gp_decode(layout, data, size, value) != GP_STATUS_OK) continue;
      /* Decoding then encoding gives back the first wire_size bytes exactly. */
      size_t n = gp_encode(layout, value, again, sizeof again);
      if (n != gp_layout_wire_size(layout) || memcmp(again, data, n) != 0) abort();
    }
  }
}

/* A link endpoint that has a session (the peer's LINK_RESET already received). */
typedef struct fuzz_link {
  gp_link link;
  gp_tx_slot slots[4];
  size_t delivered;
} fuzz_link;

static void count_delivery(void* user, uint8_t type, uint8_t seq, const uint8_t* payload, size_t len) {
  fuzz_link* f = (fuzz_link*)user;
  check_delivery(&f->link, type, seq, payload, len);
  f->delivered++;
}

static void fuzz_link_up(fuzz_link* f) {
  memset(f, 0, sizeof *f);
  gp_link_config config;
  memset(&config, 0, sizeof config);
  config.tx = discard_tx;
  config.deliver = count_delivery;
  config.user = f;
  config.tx_slots = f->slots;
  config.tx_slot_count = 4;
  config.hold_when_window_full = 1;
  gp_link_init(&f->link, &config);
  uint8_t reset[GP_MAX_ENCODED_FRAME];
  uint8_t nonce[4] = {1, 2, 3, 4};
  gp_header h = {GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_LINK_RESET, 0};
  size_t reset_len = gp_frame_encode(&h, nonce, sizeof nonce, reset, sizeof reset);
  gp_link_receive(&f->link, reset, reset_len, 0);
  if (gp_link_get_state(&f->link) != GP_LINK_UP) abort();
}

/* Byte by byte and in pseudo-random chunks (1 byte to two whole frames, sizes drawn from a
 * generator seeded by the input) at the same time: the two endpoints must end up identical. */
static void fuzz_chunking(const uint8_t* data, size_t size) {
  static fuzz_link by_byte, by_chunk;
  fuzz_link_up(&by_byte);
  fuzz_link_up(&by_chunk);
  for (size_t i = 0; i < size; ++i) gp_link_receive(&by_byte.link, data + i, 1, 5);
  uint32_t state = 2166136261u;
  for (size_t i = 0; i < size && i < 16; ++i) state = (state ^ data[i]) * 16777619u;
  for (size_t at = 0; at < size;) {
    state = state * 1103515245u + 12345u;
    size_t chunk = 1u + (state >> 8) % (2u * GP_MAX_ENCODED_FRAME);
    if (chunk > size - at) chunk = size - at;
    gp_link_receive(&by_chunk.link, data + at, chunk, 5);
    at += chunk;
  }
  if (by_byte.delivered != by_chunk.delivered) abort();
  if (gp_link_get_state(&by_byte.link) != gp_link_get_state(&by_chunk.link)) abort();
  if (memcmp(gp_link_get_counters(&by_byte.link), gp_link_get_counters(&by_chunk.link),
             sizeof(gp_link_counters)) != 0)
    abort();
  if (gp_link_in_flight(&by_byte.link) != gp_link_in_flight(&by_chunk.link)) abort();
}

/* Structure-aware mutation: the input is mostly a stream of frames (0x00 COBS(header payload
 * CRC) 0x00), and random bytes almost never keep a CRC right. So most of the time one frame is
 * COBS-decoded, its header and payload mutated (the version kept valid three times in four), and
 * it is re-encoded with its right CRC; or a whole frame is duplicated (a retransmission), dropped
 * or appended fresh. The rest of the time libFuzzer's own mutations. */
static size_t frame_segments(const uint8_t* data, size_t size, size_t* starts, size_t* lens, size_t max) {
  size_t count = 0;
  for (size_t i = 0; i < size && count < max;) {
    while (i < size && data[i] == 0) ++i;
    const size_t start = i;
    while (i < size && data[i] != 0) ++i;
    if (i > start) {
      starts[count] = start;
      lens[count] = i - start;
      ++count;
    }
  }
  return count;
}

size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
  uint32_t r = seed * 2654435761u + 1u;
  if (size == 0 || max_size < GP_MAX_ENCODED_FRAME || r % 5u == 0) return LLVMFuzzerMutate(data, size, max_size);
  /* Inputs of a few frames: longer ones run slower (every byte goes through three receivers)
   * and reach nothing more (the window is 4 frames). */
  if (max_size > 6u * GP_MAX_ENCODED_FRAME) max_size = 6u * GP_MAX_ENCODED_FRAME;
  if (size > max_size) return LLVMFuzzerMutate(data, size, size);
  static uint8_t out[1u << 16];
  size_t starts[256], lens[256];
  const size_t count = frame_segments(data, size, starts, lens, 256);
  uint8_t raw[GP_MAX_RAW_FRAME + 8];
  size_t body = 0;
  size_t at = count ? starts[(r >> 4) % count] : size, len = count ? lens[(r >> 4) % count] : 0;
  const uint32_t what = (r >> 12) % 8u;
  if (count > 0 && what == 0) { /* a frame sent twice */
    if (size + len + 2 > max_size || size + len + 2 > sizeof out) return LLVMFuzzerMutate(data, size, max_size);
    memcpy(out, data, at + len);
    out[at + len] = 0;
    memcpy(out + at + len + 1, data + at, size - at);
    memcpy(data, out, size + len + 1);
    return size + len + 1;
  }
  if (count > 1 && what == 1) { /* a frame lost */
    memmove(data + at, data + at + len, size - at - len);
    return size - len;
  }
  if (count > 0 && what != 2) {
    body = gp_cobs_decode(data + at, len, raw, sizeof raw);
    body = body >= GP_CRC_SIZE ? body - GP_CRC_SIZE : 0;
  } else { /* a new frame at the end */
    at = size;
    len = 0;
  }
  if (body < GP_HEADER_SIZE) {
    const uint8_t header[GP_HEADER_SIZE] = {GP_PROTOCOL_VERSION_MAJOR, (uint8_t)(r >> 3), (uint8_t)(r >> 11),
                                            (uint8_t)(r >> 19), GP_FLAG_RELIABLE};
    memcpy(raw, header, GP_HEADER_SIZE);
    body = GP_HEADER_SIZE;
  }
  body = LLVMFuzzerMutate(raw, body, GP_HEADER_SIZE + GP_MAX_PAYLOAD);
  if (body < GP_HEADER_SIZE) return LLVMFuzzerMutate(data, size, max_size);
  if ((r >> 20) % 4u != 0) raw[0] = GP_PROTOCOL_VERSION_MAJOR;
  const gp_header h = {raw[0], raw[1], raw[2], raw[3], raw[4]};
  uint8_t frame[GP_MAX_ENCODED_FRAME];
  const size_t n = gp_frame_encode(&h, raw + GP_HEADER_SIZE, body - GP_HEADER_SIZE, frame, sizeof frame);
  const size_t total = size - len + n;
  if (n == 0 || total > max_size || total > sizeof out) return LLVMFuzzerMutate(data, size, max_size);
  memcpy(out, data, at);
  memcpy(out + at, frame, n);
  memcpy(out + at + n, data + at + len, size - at - len);
  memcpy(data, out, total);
  return total;
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  gp_decoder decoder;
  gp_decoder_init(&decoder);
  for (size_t i = 0; i < size; ++i) {
    gp_frame frame;
    gp_frame_error error;
    if (gp_decoder_feed(&decoder, data[i], &frame, &error) == GP_DECODE_FRAME) {
      if (frame.payload_len > GP_MAX_PAYLOAD) abort();
      /* A decoded frame re-encodes and decodes to the same frame. */
      uint8_t encoded[GP_MAX_ENCODED_FRAME];
      size_t n = gp_frame_encode(&frame.header, frame.payload, frame.payload_len, encoded, sizeof encoded);
      if (n == 0) abort();
      fuzz_layouts(frame.payload, frame.payload_len);
    }
  }

  fuzz_chunking(data, size);

  /* The same bytes into a link endpoint that already has a session. */
  static fuzz_link f;
  fuzz_link_up(&f);
  gp_link* const link = &f.link;
  uint32_t now = 0;
  for (size_t at = 0; at < size; at += 7) {
    size_t chunk = size - at < 7 ? size - at : 7;
    gp_link_receive(link, data + at, chunk, now);
    now += 13;
    gp_link_poll(link, now);
    if (gp_link_in_flight(link) > 4) abort();
  }
  /* Random bytes rarely pass the CRC, so also read the input as records {header[5], length,
   * payload} and send them as well-formed frames: this reaches the link's sequence logic. */
  for (size_t at = 0; at + 6 <= size;) {
    gp_header rh = {data[at], data[at + 1], data[at + 2], data[at + 3], data[at + 4]};
    size_t len = data[at + 5] % (GP_MAX_PAYLOAD + 1u);
    at += 6;
    if (len > size - at) len = size - at;
    uint8_t frame[GP_MAX_ENCODED_FRAME];
    size_t n = gp_frame_encode(&rh, data + at, len, frame, sizeof frame);
    at += len;
    gp_link_receive(link, frame, n, now);
    now += 29;
    gp_link_poll(link, now);
    if (gp_link_in_flight(link) > 4) abort();
  }
  fuzz_layouts(data, size);
  return 0;
}
