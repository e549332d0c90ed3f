// C++ side of the vector test: protocol/vectors/messages.json (written by an independent Python
// implementation) is decoded field by field through the message table and re-encoded.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/wire.h"

namespace {

using nlohmann::json;

std::vector<uint8_t> from_hex(const std::string& hex) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

const gp_layout* layout_named(const std::string& name) {
  static const std::map<std::string, const gp_layout*> layouts = {
      {"link_reset", &gp_link_reset_layout},
      {"identify_reply", &gp_identify_reply_layout},
      {"status_reply", &gp_status_reply_layout},
      {"config_set_request", &gp_config_set_request_layout},
      {"config_reply", &gp_config_reply_layout},
      {"home_request", &gp_home_request_layout},
      {"move_request", &gp_move_request_layout},
      {"triggered_event", &gp_triggered_event_layout},
      {"fault_event", &gp_fault_event_layout},
  };
  auto it = layouts.find(name);
  return it == layouts.end() ? nullptr : it->second;
}

// Element `i` of a numeric field of a decoded struct, widened to int64.
int64_t read_element(const gp_field& f, const uint8_t* base, size_t i) {
  const uint8_t* p = base + f.offset;
  switch (f.kind) {
    case GP_U8: return p[i];
    case GP_U16: { uint16_t v; std::memcpy(&v, p + 2 * i, 2); return v; }
    case GP_U32: { uint32_t v; std::memcpy(&v, p + 4 * i, 4); return v; }
    case GP_I32: { int32_t v; std::memcpy(&v, p + 4 * i, 4); return v; }
    case GP_U64: { uint64_t v; std::memcpy(&v, p + 8 * i, 8); return static_cast<int64_t>(v); }
    default: return 0;
  }
}

void write_element(const gp_field& f, uint8_t* base, size_t i, int64_t value) {
  uint8_t* p = base + f.offset;
  switch (f.kind) {
    case GP_U8: p[i] = static_cast<uint8_t>(value); break;
    case GP_U16: { auto v = static_cast<uint16_t>(value); std::memcpy(p + 2 * i, &v, 2); break; }
    case GP_U32: { auto v = static_cast<uint32_t>(value); std::memcpy(p + 4 * i, &v, 4); break; }
    case GP_I32: { auto v = static_cast<int32_t>(value); std::memcpy(p + 4 * i, &v, 4); break; }
    case GP_U64: { auto v = static_cast<uint64_t>(value); std::memcpy(p + 8 * i, &v, 8); break; }
    default: break;
  }
}

void expect_fields_equal(const gp_layout& layout, const uint8_t* decoded, const json& fields,
                         const std::string& where) {
  ASSERT_EQ(fields.size(), layout.field_count) << where;
  for (uint8_t k = 0; k < layout.field_count; ++k) {
    const gp_field& f = layout.fields[k];
    SCOPED_TRACE(where + "." + f.name);
    ASSERT_TRUE(fields.contains(f.name));
    const json& want = fields.at(f.name);
    if (f.kind == GP_TEXT) {
      std::string got(reinterpret_cast<const char*>(decoded + f.offset), f.count);
      EXPECT_EQ(got.substr(0, got.find('\0')), want.get<std::string>());
    } else if (f.kind == GP_BYTES) {
      EXPECT_EQ(std::vector<uint8_t>(decoded + f.offset, decoded + f.offset + f.count),
                from_hex(want.get<std::string>()));
    } else if (f.count == 1) {
      EXPECT_EQ(read_element(f, decoded, 0), want.get<int64_t>());
    } else {
      for (size_t i = 0; i < f.count; ++i) EXPECT_EQ(read_element(f, decoded, i), want.at(i).get<int64_t>());
    }
  }
}

void build_from_json(const gp_layout& layout, const json& fields, uint8_t* out) {
  std::memset(out, 0, layout.struct_size);
  for (uint8_t k = 0; k < layout.field_count; ++k) {
    const gp_field& f = layout.fields[k];
    const json& v = fields.at(f.name);
    if (f.kind == GP_TEXT) {
      std::string text = v.get<std::string>();
      std::memcpy(out + f.offset, text.data(), text.size());
    } else if (f.kind == GP_BYTES) {
      auto bytes = from_hex(v.get<std::string>());
      std::memcpy(out + f.offset, bytes.data(), bytes.size());
    } else if (f.count == 1) {
      write_element(f, out, 0, v.get<int64_t>());
    } else {
      for (size_t i = 0; i < f.count; ++i) write_element(f, out, i, v.at(i).get<int64_t>());
    }
  }
}

json load_vectors() {
  std::ifstream in(std::string(GONIOCAL_SOURCE_DIR) + "/protocol/vectors/messages.json");
  return json::parse(in);
}

TEST(Vectors, EveryMessageDecodesAndReencodes) {
  json vectors = load_vectors();
  ASSERT_GE(vectors.size(), 10u);
  for (const json& v : vectors) {
    const std::string name = v.at("name");
    SCOPED_TRACE(name);
    if (v.at("layout") == "status_reply_1_0") continue;  // an older peer's payload: the next test
    auto encoded = from_hex(v.at("frame"));
    auto payload = from_hex(v.at("payload"));

    gp_decoder decoder;
    gp_decoder_init(&decoder);
    gp_frame frame{};
    gp_frame_error error = GP_FRAME_OK;
    int frames = 0;
    for (uint8_t byte : encoded) {
      auto r = gp_decoder_feed(&decoder, byte, &frame, &error);
      ASSERT_NE(r, GP_DECODE_ERROR) << gp_frame_error_name(error);
      if (r == GP_DECODE_FRAME) ++frames;
    }
    ASSERT_EQ(frames, 1);
    const json& h = v.at("header");
    EXPECT_EQ(frame.header.version, h.at("version").get<int>());
    EXPECT_EQ(frame.header.seq, h.at("seq").get<int>());
    EXPECT_EQ(frame.header.ack, h.at("ack").get<int>());
    EXPECT_EQ(frame.header.type, h.at("type").get<int>());
    EXPECT_EQ(frame.header.flags, h.at("flags").get<int>());
    ASSERT_EQ(std::vector<uint8_t>(frame.payload, frame.payload + frame.payload_len), payload);

    const gp_layout* layout = v.at("layout").is_null() ? nullptr : layout_named(v.at("layout"));
    alignas(8) uint8_t decoded[256];
    alignas(8) uint8_t rebuilt[256];
    std::vector<uint8_t> reencoded(GP_MAX_PAYLOAD);
    size_t reencoded_len = 0;
    if (!v.at("response").is_null()) {
      gp_response_header rh{};
      ASSERT_EQ(gp_decode_response(payload.data(), payload.size(), &rh, layout, decoded), GP_STATUS_OK);
      const json& r = v.at("response");
      EXPECT_EQ(rh.request_seq, r.at("request_seq").get<int>());
      EXPECT_EQ(rh.status, r.at("status").get<int>());
      EXPECT_EQ(rh.bad_field, r.at("bad_field").get<int>());
      const bool has_body = rh.status == GP_STATUS_OK && layout != nullptr;
      if (has_body) {
        expect_fields_equal(*layout, decoded, v.at("fields"), name);
        build_from_json(*layout, v.at("fields"), rebuilt);
      }
      reencoded_len = gp_encode_response(&rh, has_body ? layout : nullptr, rebuilt,
                                         reencoded.data(), reencoded.size());
    } else if (layout != nullptr) {
      ASSERT_EQ(gp_decode(layout, payload.data(), payload.size(), decoded), GP_STATUS_OK);
      expect_fields_equal(*layout, decoded, v.at("fields"), name);
      build_from_json(*layout, v.at("fields"), rebuilt);
      reencoded_len = gp_encode(layout, rebuilt, reencoded.data(), reencoded.size());
    }
    reencoded.resize(reencoded_len);
    EXPECT_EQ(reencoded, payload);

    std::vector<uint8_t> frame_again(GP_MAX_ENCODED_FRAME);
    size_t n = gp_frame_encode(&frame.header, reencoded.data(), reencoded.size(), frame_again.data(),
                               frame_again.size());
    frame_again.resize(n);
    EXPECT_EQ(frame_again, encoded);
  }
}

TEST(Vectors, AStatusReplyOfA1_0PeerDecodesByItsMinorVersion) {
  for (const json& v : load_vectors()) {
    if (v.at("name") != "get_status_reply_1_0") continue;
    const auto payload = from_hex(v.at("payload"));
    const uint8_t* body = payload.data() + 3;
    const size_t len = payload.size() - 3;
    alignas(8) uint8_t decoded[sizeof(gp_status_reply)];
    EXPECT_EQ(len, gp_layout_wire_size_for_minor(&gp_status_reply_layout, 0));
    EXPECT_LT(len, gp_layout_wire_size(&gp_status_reply_layout));
    EXPECT_EQ(gp_decode(&gp_status_reply_layout, body, len, decoded), GP_STATUS_BAD_LENGTH) << "as a 1.1 payload";
    uint8_t fields = 0;
    ASSERT_EQ(gp_decode_for_minor(&gp_status_reply_layout, 0, body, len, decoded, &fields), GP_STATUS_OK);
    EXPECT_EQ(fields, 13);
    gp_layout prefix = gp_status_reply_layout;
    prefix.field_count = fields;
    expect_fields_equal(prefix, decoded, v.at("fields"), "get_status_reply_1_0");
    gp_status_reply s;
    std::memcpy(&s, decoded, sizeof s);
    EXPECT_EQ(s.target[0], 0) << "absent fields are zeroed";
    EXPECT_EQ(s.rx_overruns, 0u);
    EXPECT_EQ(gp_decode_for_minor(&gp_status_reply_layout, 1, body, len, decoded, nullptr), GP_STATUS_BAD_LENGTH)
        << "a 1.1 peer must send the 1.1 fields";
    EXPECT_EQ(gp_decode_for_minor(&gp_status_reply_layout, 0, body, len - 1, decoded, nullptr), GP_STATUS_BAD_LENGTH);
    return;
  }
  FAIL() << "no get_status_reply_1_0 vector";
}

TEST(Vectors, IdentifyVectorCarriesThisBuildsMessageTableHash) {
  // If this fails, the message table changed: bump the version as SPEC.md 7 says, update
  // make_vectors.py and regenerate the vectors.
  for (const json& v : load_vectors()) {
    if (v.at("name") == "identify_reply") {
      EXPECT_EQ(v.at("fields").at("message_table_hash").get<uint32_t>(), gp_message_table_hash());
      return;
    }
  }
  FAIL() << "no identify_reply vector";
}

}  // namespace
