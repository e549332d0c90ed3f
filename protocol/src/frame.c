/* Frames: header + payload + CRC-32, COBS-encoded, terminated by 0x00; and the streaming
 * decoder that resynchronises on the next delimiter after garbage. */
#include <string.h>

#include "goniocal/protocol/wire.h"

void gp_put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}
void gp_put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (uint8_t)((v >> (8 * i)) & 0xFFu);
}
void gp_put_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = (uint8_t)((v >> (8 * i)) & 0xFFu);
}
uint16_t gp_get_u16(const uint8_t* p) { return (uint16_t)(p[0] | (p[1] << 8)); }
uint32_t gp_get_u32(const uint8_t* p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
uint64_t gp_get_u64(const uint8_t* p) {
  return (uint64_t)gp_get_u32(p) | ((uint64_t)gp_get_u32(p + 4) << 32);
}

size_t gp_frame_encode(const gp_header* header, const uint8_t* payload, size_t payload_len,
                       uint8_t* out, size_t cap) {
  uint8_t raw[GP_MAX_RAW_FRAME];
  if (payload_len > GP_MAX_PAYLOAD || (payload_len > 0 && payload == NULL)) return 0;
  raw[0] = header->version;
  raw[1] = header->seq;
  raw[2] = header->ack;
  raw[3] = header->type;
  raw[4] = header->flags;
  if (payload_len > 0) memcpy(raw + GP_HEADER_SIZE, payload, payload_len);
  size_t body = GP_HEADER_SIZE + payload_len;
  gp_put_u32(raw + body, gp_crc32(raw, body));
  if (cap < 2) return 0;
  out[0] = GP_FRAME_DELIMITER;
  size_t n = gp_cobs_encode(raw, body + GP_CRC_SIZE, out + 1, cap - 1);
  if (n == 0 || n + 2 > cap) return 0;
  out[n + 1] = GP_FRAME_DELIMITER;
  return n + 2;
}

gp_frame_error gp_frame_parse(const uint8_t* raw, size_t len, gp_frame* frame) {
  if (len < GP_HEADER_SIZE + GP_CRC_SIZE) return GP_FRAME_TOO_SHORT;
  if (len > GP_MAX_RAW_FRAME) return GP_FRAME_TOO_LONG;
  size_t body = len - GP_CRC_SIZE;
  if (gp_crc32(raw, body) != gp_get_u32(raw + body)) return GP_FRAME_BAD_CRC;
  frame->header.version = raw[0];
  frame->header.seq = raw[1];
  frame->header.ack = raw[2];
  frame->header.type = raw[3];
  frame->header.flags = raw[4];
  frame->payload = raw + GP_HEADER_SIZE;
  frame->payload_len = body - GP_HEADER_SIZE;
  if (frame->header.version != GP_PROTOCOL_VERSION_MAJOR) return GP_FRAME_BAD_VERSION;
  return GP_FRAME_OK;
}

const char* gp_frame_error_name(gp_frame_error error) {
  switch (error) {
    case GP_FRAME_OK: return "ok";
    case GP_FRAME_TOO_SHORT: return "frame too short";
    case GP_FRAME_TOO_LONG: return "frame too long";
    case GP_FRAME_BAD_CRC: return "CRC mismatch";
    case GP_FRAME_BAD_COBS: return "malformed COBS";
    case GP_FRAME_OVERFLOW: return "no delimiter within the maximum frame length";
    case GP_FRAME_BAD_VERSION: return "unsupported protocol version";
  }
  return "unknown frame error";
}

void gp_decoder_init(gp_decoder* decoder) { memset(decoder, 0, sizeof *decoder); }

gp_decode_result gp_decoder_feed(gp_decoder* decoder, uint8_t byte, gp_frame* frame,
                                 gp_frame_error* error) {
  if (byte != GP_FRAME_DELIMITER) {
    if (decoder->overflowed) return GP_DECODE_NONE;
    if (decoder->fill == sizeof decoder->encoded) {
      decoder->overflowed = 1;
      decoder->fill = 0;
      ++decoder->framing_errors;
      *error = GP_FRAME_OVERFLOW;
      return GP_DECODE_ERROR;
    }
    decoder->encoded[decoder->fill++] = byte;
    return GP_DECODE_NONE;
  }
  /* Delimiter: a frame (or the garbage before it) ends here. */
  size_t fill = decoder->fill;
  int was_overflowed = decoder->overflowed;
  decoder->fill = 0;
  decoder->overflowed = 0;
  if (was_overflowed || fill == 0) return GP_DECODE_NONE; /* already reported / idle fill */
  size_t raw_len = gp_cobs_decode(decoder->encoded, fill, decoder->raw, sizeof decoder->raw);
  gp_frame_error parsed = raw_len == 0 ? GP_FRAME_BAD_COBS
                                       : gp_frame_parse(decoder->raw, raw_len, frame);
  if (parsed == GP_FRAME_OK) {
    ++decoder->frames_ok;
    return GP_DECODE_FRAME;
  }
  if (parsed == GP_FRAME_BAD_CRC) {
    ++decoder->crc_errors;
  } else if (parsed != GP_FRAME_BAD_VERSION) {
    ++decoder->framing_errors;
  }
  *error = parsed;
  return GP_DECODE_ERROR;
}
