/* Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999). Each block starts with a code
 * byte c: c-1 data bytes follow, then an implied 0x00 unless c == 0xFF or the block is last. */
#include "goniocal/protocol/wire.h"

size_t gp_cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap) {
  size_t code_at = 0;
  size_t w = 1;
  uint8_t code = 1;
  for (size_t r = 0; r < len; ++r) {
    if (in[r] == 0) {
      if (w >= cap) return 0;
      out[code_at] = code;
      code_at = w++;
      code = 1;
      continue;
    }
    if (w >= cap) return 0;
    out[w++] = in[r];
    ++code;
    if (code == 0xFF) {
      /* A full block ends without an implied zero; start the next one only if data follows. */
      out[code_at] = code;
      if (r + 1 == len) return w;
      if (w >= cap) return 0;
      code_at = w++;
      code = 1;
    }
  }
  if (code_at >= cap) return 0;
  out[code_at] = code;
  return w;
}

size_t gp_cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap) {
  size_t r = 0;
  size_t w = 0;
  while (r < len) {
    uint8_t code = in[r++];
    if (code == 0) return 0;
    if (r + (size_t)(code - 1u) > len) return 0;
    for (uint8_t i = 1; i < code; ++i) {
      if (in[r] == 0 || w >= cap) return 0;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < len) {
      if (w >= cap) return 0;
      out[w++] = 0;
    }
  }
  return w;
}
