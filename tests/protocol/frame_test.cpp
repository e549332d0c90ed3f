// CRC, COBS and the streaming decoder: check values, round trips, resynchronisation after
// garbage, and detection of every single-byte corruption of a frame.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/wire.h"

namespace {

using Bytes = std::vector<uint8_t>;

Bytes encode_frame(const gp_header& header, const Bytes& payload) {
  Bytes out(GP_MAX_ENCODED_FRAME);
  size_t n = gp_frame_encode(&header, payload.data(), payload.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

struct Decoded {
  std::vector<gp_header> headers;
  std::vector<Bytes> payloads;
  std::vector<gp_frame_error> errors;
};

Decoded feed_all(gp_decoder& decoder, const Bytes& bytes) {
  Decoded d;
  for (uint8_t b : bytes) {
    gp_frame frame{};
    gp_frame_error error = GP_FRAME_OK;
    auto r = gp_decoder_feed(&decoder, b, &frame, &error);
    if (r == GP_DECODE_FRAME) {
      d.headers.push_back(frame.header);
      d.payloads.emplace_back(frame.payload, frame.payload + frame.payload_len);
    } else if (r == GP_DECODE_ERROR) {
      d.errors.push_back(error);
    }
  }
  return d;
}

bool same_header(const gp_header& a, const gp_header& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Crc32, CheckValues) {
  const char* check = "123456789";
  EXPECT_EQ(gp_crc32(reinterpret_cast<const uint8_t*>(check), 9), 0xCBF43926u);
  EXPECT_EQ(gp_crc32(nullptr, 0), 0x00000000u);
  const uint8_t zeros[4] = {0, 0, 0, 0};
  EXPECT_EQ(gp_crc32(zeros, 4), 0x2144DF1Cu);
  // Chaining gives the same CRC as one pass.
  EXPECT_EQ(gp_crc32_update(gp_crc32(reinterpret_cast<const uint8_t*>(check), 4),
                            reinterpret_cast<const uint8_t*>(check) + 4, 5),
            0xCBF43926u);
}

TEST(Cobs, KnownEncodings) {
  const Bytes in = {0x11, 0x22, 0x00, 0x33};
  Bytes out(16);
  ASSERT_EQ(gp_cobs_encode(in.data(), in.size(), out.data(), out.size()), 5u);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 5), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  const Bytes zero = {0x00};
  ASSERT_EQ(gp_cobs_encode(zero.data(), 1, out.data(), out.size()), 2u);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 2), (Bytes{0x01, 0x01}));
}

TEST(Cobs, RoundTripsEveryLengthAndRunPattern) {
  std::mt19937 rng(1234);
  for (size_t len = 0; len < 600; ++len) {
    for (int pattern = 0; pattern < 3; ++pattern) {
      Bytes in(len);
      for (auto& b : in) {
        // 0: no zeros (long 254-byte runs), 1: random, 2: mostly zeros
        auto r = static_cast<uint32_t>(rng());
        b = pattern == 0 ? static_cast<uint8_t>(1 + r % 255)
                         : pattern == 1 ? static_cast<uint8_t>(r) : static_cast<uint8_t>(r % 4 == 0 ? r >> 8 : 0);
      }
      Bytes enc(GP_COBS_MAX_ENCODED(len));
      size_t n = gp_cobs_encode(in.data(), in.size(), enc.data(), enc.size());
      ASSERT_GT(n, 0u) << len;
      for (size_t i = 0; i < n; ++i) ASSERT_NE(enc[i], 0) << "len " << len;
      Bytes dec(len + 1);
      size_t m = gp_cobs_decode(enc.data(), n, dec.data(), dec.size());
      if (len == 0) {
        continue;  // empty decodes to length 0, which is also "malformed"
      }
      ASSERT_EQ(m, len) << "pattern " << pattern;
      dec.resize(m);
      ASSERT_EQ(dec, in);
      // Too small an output buffer is refused, never overrun.
      if (n > 1) {
        EXPECT_EQ(gp_cobs_encode(in.data(), in.size(), enc.data(), n - 1), 0u);
      }
    }
  }
}

TEST(Cobs, RejectsMalformedInput) {
  Bytes out(16);
  const Bytes runs_past_end = {0x05, 0x11, 0x22};
  EXPECT_EQ(gp_cobs_decode(runs_past_end.data(), runs_past_end.size(), out.data(), out.size()), 0u);
  const Bytes has_zero = {0x03, 0x00, 0x22};
  EXPECT_EQ(gp_cobs_decode(has_zero.data(), has_zero.size(), out.data(), out.size()), 0u);
}

TEST(Frame, RoundTripsEveryPayloadLength) {
  gp_decoder decoder;
  gp_decoder_init(&decoder);
  for (size_t len = 0; len <= GP_MAX_PAYLOAD; ++len) {
    Bytes payload(len);
    for (size_t i = 0; i < len; ++i) payload[i] = static_cast<uint8_t>(i * 37 % 5 == 0 ? 0 : i);
    gp_header h{GP_PROTOCOL_VERSION_MAJOR, static_cast<uint8_t>(len), 7, GP_MSG_MOVE, GP_FLAG_RELIABLE};
    Bytes enc = encode_frame(h, payload);
    ASSERT_FALSE(enc.empty());
    ASSERT_LE(enc.size(), GP_MAX_ENCODED_FRAME);
    Decoded d = feed_all(decoder, enc);
    ASSERT_EQ(d.headers.size(), 1u);
    EXPECT_TRUE(same_header(d.headers[0], h));
    EXPECT_EQ(d.payloads[0], payload);
    EXPECT_TRUE(d.errors.empty());
  }
  gp_header h{GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_MOVE, 0};
  Bytes too_long(GP_MAX_PAYLOAD + 1, 0x55);
  Bytes out(2 * GP_MAX_ENCODED_FRAME);
  EXPECT_EQ(gp_frame_encode(&h, too_long.data(), too_long.size(), out.data(), out.size()), 0u);
}

TEST(Frame, ResynchronisesAfterRandomGarbage) {
  std::mt19937 rng(42);
  gp_decoder decoder;
  gp_decoder_init(&decoder);
  for (int round = 0; round < 300; ++round) {
    Bytes garbage(rng() % 1200);
    for (auto& b : garbage) b = static_cast<uint8_t>(rng());
    gp_header h{GP_PROTOCOL_VERSION_MAJOR, static_cast<uint8_t>(round), 0, GP_MSG_EVENT_SETTLED,
                GP_FLAG_RELIABLE};
    Bytes payload(12);
    for (auto& b : payload) b = static_cast<uint8_t>(rng());
    Bytes stream = garbage;
    Bytes frame = encode_frame(h, payload);
    stream.insert(stream.end(), frame.begin(), frame.end());
    Decoded d = feed_all(decoder, stream);
    // Garbage may by chance hold a valid frame only with probability ~2^-32; the real frame
    // must always be the last one decoded.
    ASSERT_FALSE(d.headers.empty()) << "round " << round;
    EXPECT_TRUE(same_header(d.headers.back(), h));
    EXPECT_EQ(d.payloads.back(), payload);
  }
  EXPECT_GT(decoder.crc_errors + decoder.framing_errors, 0u);
}

TEST(Frame, DetectsEverySingleByteCorruption) {
  const gp_move_request move{3, GP_MOVE_ABSOLUTE, GP_MOVE_TRIGGER_WHEN_SETTLED, {262144, -65536}};
  Bytes payload(GP_MAX_PAYLOAD);
  payload.resize(gp_encode(&gp_move_request_layout, &move, payload.data(), payload.size()));
  const gp_header h{GP_PROTOCOL_VERSION_MAJOR, 4, 3, GP_MSG_MOVE, GP_FLAG_RELIABLE};
  const Bytes good = encode_frame(h, payload);
  const gp_header next_h{GP_PROTOCOL_VERSION_MAJOR, 5, 3, GP_MSG_STOP, GP_FLAG_RELIABLE};
  const Bytes next = encode_frame(next_h, {});
  size_t corruptions = 0;
  // Every byte, the delimiters included, every other value.
  for (size_t pos = 0; pos < good.size(); ++pos) {
    for (int value = 0; value < 256; ++value) {
      if (value == good[pos]) continue;
      Bytes bad = good;
      bad[pos] = static_cast<uint8_t>(value);
      bad.insert(bad.end(), next.begin(), next.end());
      gp_decoder decoder;
      gp_decoder_init(&decoder);
      Decoded d = feed_all(decoder, bad);
      ASSERT_EQ(d.headers.size(), 1u) << "byte " << pos << " = " << value;
      ASSERT_TRUE(same_header(d.headers[0], next_h)) << "byte " << pos << " = " << value;
      ASSERT_FALSE(d.errors.empty());
      ++corruptions;
    }
  }
  EXPECT_EQ(corruptions, good.size() * 255);
}

TEST(Frame, OverlongRunIsDiscardedUntilTheNextDelimiter) {
  gp_decoder decoder;
  gp_decoder_init(&decoder);
  Bytes noise(3 * GP_MAX_ENCODED_FRAME, 0x41);
  const gp_header h{GP_PROTOCOL_VERSION_MAJOR, 1, 0, GP_MSG_HEARTBEAT, GP_FLAG_RELIABLE};
  Bytes frame = encode_frame(h, {1, 2, 3, 4});
  noise.insert(noise.end(), frame.begin(), frame.end());
  Decoded d = feed_all(decoder, noise);
  ASSERT_EQ(d.errors.size(), 1u);
  EXPECT_EQ(d.errors[0], GP_FRAME_OVERFLOW);
  ASSERT_EQ(d.headers.size(), 1u);
  EXPECT_TRUE(same_header(d.headers[0], h));
}

TEST(Frame, OtherProtocolVersionIsReportedNotDelivered) {
  gp_decoder decoder;
  gp_decoder_init(&decoder);
  const gp_header h{GP_PROTOCOL_VERSION_MAJOR + 1, 0, 0, GP_MSG_IDENTIFY, GP_FLAG_RELIABLE};
  Decoded d = feed_all(decoder, encode_frame(h, {}));
  EXPECT_TRUE(d.headers.empty());
  ASSERT_EQ(d.errors.size(), 1u);
  EXPECT_EQ(d.errors[0], GP_FRAME_BAD_VERSION);
}

TEST(Messages, TableIsConsistent) {
  for (size_t i = 0; i < gp_message_table_size; ++i) {
    const gp_message_desc& m = gp_message_table[i];
    SCOPED_TRACE(m.name);
    EXPECT_EQ(gp_find_message(m.type), &m) << "duplicate type";
    EXPECT_EQ(m.type & GP_RESPONSE_BIT, 0) << "the response bit is reserved for replies";
    for (const gp_layout* layout : {m.request, m.reply}) {
      if (layout == nullptr) continue;
      EXPECT_LE(gp_layout_wire_size(layout) + gp_layout_wire_size(&gp_response_header_layout), GP_MAX_PAYLOAD);
      size_t end = 0;
      for (uint8_t f = 0; f < layout->field_count; ++f) {
        end = std::max<size_t>(end, layout->fields[f].offset + gp_field_wire_size(&layout->fields[f]));
      }
      EXPECT_LE(end, layout->struct_size);
    }
  }
  EXPECT_STREQ(gp_message_name(GP_MSG_IDENTIFY | GP_RESPONSE_BIT), "IDENTIFY reply");
  EXPECT_STREQ(gp_message_name(0x7E), "unknown message");
}

TEST(Messages, DecodeRefusesShortPayloadAndIgnoresAppendedFields) {
  const gp_move_request move{1, GP_MOVE_RELATIVE, 0, {-5, 7}};
  Bytes buf(GP_MAX_PAYLOAD);
  size_t n = gp_encode(&gp_move_request_layout, &move, buf.data(), buf.size());
  ASSERT_EQ(n, 11u);
  gp_move_request out{};
  EXPECT_EQ(gp_decode(&gp_move_request_layout, buf.data(), n - 1, &out), GP_STATUS_BAD_LENGTH);
  EXPECT_EQ(gp_decode(&gp_move_request_layout, buf.data(), n + 4, &out), GP_STATUS_OK);
  EXPECT_EQ(out.axis_mask, 1);
  EXPECT_EQ(out.mode, GP_MOVE_RELATIVE);
  EXPECT_EQ(out.target[0], -5);
  EXPECT_EQ(out.target[1], 7);
  EXPECT_EQ(gp_encode(&gp_move_request_layout, &move, buf.data(), n - 1), 0u);
}

}  // namespace
