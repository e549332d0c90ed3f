/* C side of the vector test: every frame in protocol/vectors/frames.txt decodes to its header
 * and payload, and re-encoding the header and payload gives the same bytes. Exit 0 = pass. */
#include <stdio.h>
#include <string.h>

#include "goniocal/protocol/wire.h"

static size_t parse_hex(const char* text, uint8_t* out, size_t cap) {
  size_t n = 0;
  if (strcmp(text, "-") == 0) return 0;
  while (text[0] != '\0' && text[1] != '\0' && n < cap) {
    unsigned value;
    if (sscanf(text, "%2x", &value) != 1) break;
    out[n++] = (uint8_t)value;
    text += 2;
  }
  return n;
}

static int check_vector(const char* name, const gp_header* want, const uint8_t* payload,
                        size_t payload_len, const uint8_t* encoded, size_t encoded_len) {
  gp_decoder decoder;
  gp_frame frame;
  gp_frame_error error = GP_FRAME_OK;
  int frames = 0;
  gp_decoder_init(&decoder);
  for (size_t i = 0; i < encoded_len; ++i) {
    gp_decode_result r = gp_decoder_feed(&decoder, encoded[i], &frame, &error);
    if (r == GP_DECODE_ERROR) {
      fprintf(stderr, "%s: decode error at byte %zu: %s\n", name, i, gp_frame_error_name(error));
      return 1;
    }
    if (r == GP_DECODE_FRAME) {
      ++frames;
      if (memcmp(&frame.header, want, sizeof *want) != 0 || frame.payload_len != payload_len ||
          (payload_len > 0 && memcmp(frame.payload, payload, payload_len) != 0)) {
        fprintf(stderr, "%s: decoded header or payload differs from the vector\n", name);
        return 1;
      }
    }
  }
  if (frames != 1) {
    fprintf(stderr, "%s: expected exactly one frame, got %d\n", name, frames);
    return 1;
  }
  uint8_t again[GP_MAX_ENCODED_FRAME];
  size_t n = gp_frame_encode(want, payload, payload_len, again, sizeof again);
  if (n != encoded_len || memcmp(again, encoded, n) != 0) {
    fprintf(stderr, "%s: re-encoded frame differs from the vector\n", name);
    return 1;
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s protocol/vectors/frames.txt\n", argv[0]);
    return 2;
  }
  FILE* file = fopen(argv[1], "r");
  if (file == NULL) {
    perror(argv[1]);
    return 2;
  }
  char line[2048];
  int failures = 0, vectors = 0, line_no = 0;
  while (fgets(line, sizeof line, file) != NULL) {
    ++line_no;
    if (line[0] == '#' || line[0] == '\n') continue;
    char name[64], payload_hex[600], frame_hex[700];
    unsigned v, s, a, t, f;
    if (sscanf(line, "%63s %u %u %u %u %u %599s %699s", name, &v, &s, &a, &t, &f, payload_hex,
               frame_hex) != 8) {
      fprintf(stderr, "%s:%d: malformed vector line\n", argv[1], line_no);
      ++failures;
      continue;
    }
    gp_header header = {(uint8_t)v, (uint8_t)s, (uint8_t)a, (uint8_t)t, (uint8_t)f};
    uint8_t payload[GP_MAX_PAYLOAD], encoded[GP_MAX_ENCODED_FRAME];
    size_t payload_len = parse_hex(payload_hex, payload, sizeof payload);
    size_t encoded_len = parse_hex(frame_hex, encoded, sizeof encoded);
    failures += check_vector(name, &header, payload, payload_len, encoded, encoded_len);
    ++vectors;
  }
  fclose(file);
  if (vectors == 0) {
    fprintf(stderr, "%s: no vectors\n", argv[1]);
    return 1;
  }
  printf("%d vectors, %d failures\n", vectors, failures);
  return failures == 0 ? 0 : 1;
}
