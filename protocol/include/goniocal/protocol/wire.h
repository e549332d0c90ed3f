/* goniocal wire protocol, layer 1: CRC-32, COBS and frames (SPEC.md sections 2-4).
 * C99, no heap, no globals: every function works on caller-provided memory. */
#ifndef GONIOCAL_PROTOCOL_WIRE_H
#define GONIOCAL_PROTOCOL_WIRE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Protocol version carried in every frame header. A peer with another major version is refused;
 * minor versions only ever append fields to payloads (receivers ignore trailing bytes). */
#define GP_PROTOCOL_VERSION_MAJOR 1u
#define GP_PROTOCOL_VERSION_MINOR 1u

#define GP_HEADER_SIZE 5u   /* version, seq, ack, type, flags */
#define GP_CRC_SIZE 4u      /* CRC-32 (IEEE), little-endian */
#define GP_MAX_PAYLOAD 128u
#define GP_MAX_RAW_FRAME (GP_HEADER_SIZE + GP_MAX_PAYLOAD + GP_CRC_SIZE)
/* COBS adds at most one byte per 254 plus one; a frame on the wire is 0x00 COBS(...) 0x00. */
#define GP_COBS_MAX_ENCODED(n) ((n) + ((n) / 254u) + 1u)
#define GP_MAX_ENCODED_FRAME (GP_COBS_MAX_ENCODED(GP_MAX_RAW_FRAME) + 2u)
#define GP_FRAME_DELIMITER 0x00u

/* Header flag bits. */
#define GP_FLAG_RELIABLE 0x01u /* seq is valid; the receiver must acknowledge the frame */

typedef struct gp_header {
  uint8_t version; /* GP_PROTOCOL_VERSION_MAJOR */
  uint8_t seq;     /* sender's sequence number (valid with GP_FLAG_RELIABLE) */
  uint8_t ack;     /* next sequence number the sender expects from its peer (cumulative) */
  uint8_t type;    /* gp_message_type */
  uint8_t flags;   /* GP_FLAG_* */
} gp_header;

/* A decoded frame: header plus a view of the payload inside the decoder's buffer. */
typedef struct gp_frame {
  gp_header header;
  const uint8_t* payload;
  size_t payload_len;
} gp_frame;

/* CRC-32/IEEE (reflected, poly 0xEDB88320, init and xorout 0xFFFFFFFF); check value
 * gp_crc32("123456789", 9) == 0xCBF43926. Chain with gp_crc32_update(gp_crc32(a), b). */
uint32_t gp_crc32(const uint8_t* data, size_t len);
uint32_t gp_crc32_update(uint32_t crc, const uint8_t* data, size_t len);

/* COBS: encode len bytes into out (capacity cap). Returns the encoded length (no delimiter), or
 * 0 when cap is too small. The output never contains 0x00. */
size_t gp_cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap);
/* COBS decode (input without delimiter). Returns the decoded length, or 0 when the input is
 * malformed (contains 0x00, a code runs past the end) or does not fit in cap. */
size_t gp_cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap);

/* Builds header + payload + CRC, COBS-encodes it and puts a 0x00 delimiter before and after it
 * (the leading one ends any garbage on the line, so this frame is never lost to it). Returns the
 * number of bytes written to out, or 0 if payload_len > GP_MAX_PAYLOAD or cap is too small
 * (GP_MAX_ENCODED_FRAME always suffices). */
size_t gp_frame_encode(const gp_header* header, const uint8_t* payload, size_t payload_len,
                       uint8_t* out, size_t cap);

/* Checks and splits one raw (already COBS-decoded) frame. */
typedef enum gp_frame_error {
  GP_FRAME_OK = 0,
  GP_FRAME_TOO_SHORT,   /* fewer than header + CRC bytes */
  GP_FRAME_TOO_LONG,    /* payload longer than GP_MAX_PAYLOAD */
  GP_FRAME_BAD_CRC,     /* CRC mismatch */
  GP_FRAME_BAD_COBS,    /* COBS code points past the end of the frame */
  GP_FRAME_OVERFLOW,    /* bytes kept arriving without a delimiter: discarded until the next one */
  GP_FRAME_BAD_VERSION  /* header.version is not GP_PROTOCOL_VERSION_MAJOR (frame still returned) */
} gp_frame_error;

gp_frame_error gp_frame_parse(const uint8_t* raw, size_t len, gp_frame* frame);
const char* gp_frame_error_name(gp_frame_error error);

/* Streaming receiver: feed bytes as they arrive; it cuts frames at each 0x00, decodes COBS,
 * checks the CRC, and resynchronises on the next delimiter after any garbage. */
typedef struct gp_decoder {
  uint8_t encoded[GP_MAX_ENCODED_FRAME];
  uint8_t raw[GP_MAX_RAW_FRAME];
  size_t fill;
  int overflowed; /* discarding until the next delimiter */
  uint32_t frames_ok;
  uint32_t crc_errors;
  uint32_t framing_errors; /* bad COBS, too short, too long, overflow: one per discarded run */
} gp_decoder;

typedef enum gp_decode_result {
  GP_DECODE_NONE = 0, /* need more bytes */
  GP_DECODE_FRAME,    /* *frame is valid until the next call */
  GP_DECODE_ERROR     /* a run of bytes was discarded; *error says why */
} gp_decode_result;

void gp_decoder_init(gp_decoder* decoder);
/* Feeds one byte. On GP_DECODE_FRAME the frame's payload points into the decoder. */
gp_decode_result gp_decoder_feed(gp_decoder* decoder, uint8_t byte, gp_frame* frame,
                                 gp_frame_error* error);

/* Little-endian helpers used by the message codec (and handy for tests). */
void gp_put_u16(uint8_t* p, uint16_t v);
void gp_put_u32(uint8_t* p, uint32_t v);
void gp_put_u64(uint8_t* p, uint64_t v);
uint16_t gp_get_u16(const uint8_t* p);
uint32_t gp_get_u32(const uint8_t* p);
uint64_t gp_get_u64(const uint8_t* p);

#ifdef __cplusplus
}
#endif

#endif
