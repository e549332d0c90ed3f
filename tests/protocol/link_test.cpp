// The reliable link endpoint, two instances wired back to back through an in-process line that
// can drop, corrupt and cut bytes. Time is simulated, so retransmission is exercised without
// waiting.
#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"

namespace {

using Bytes = std::vector<uint8_t>;

struct Line {
  std::deque<uint8_t> bytes;
  double drop = 0.0;
  double corrupt = 0.0;
  bool cut = false;
  std::mt19937* rng = nullptr;
  void put(const uint8_t* data, size_t len) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (size_t i = 0; i < len; ++i) {
      if (cut) continue;
      if (drop > 0 && u(*rng) < drop) continue;
      uint8_t b = data[i];
      if (corrupt > 0 && u(*rng) < corrupt) b = static_cast<uint8_t>(b ^ (1u + (*rng)() % 255u));
      bytes.push_back(b);
    }
  }
};

struct Message {
  uint8_t type;
  Bytes payload;
};

struct Endpoint {
  std::string name;
  gp_link link{};
  std::vector<gp_tx_slot> slots;
  Line* out = nullptr;
  std::vector<Message> delivered;
  std::vector<gp_link_state> states;
  bool echo_commands = false;  // answer each command with type | 0x80 and the same payload
  uint32_t now = 0;

  Endpoint(std::string n, uint8_t window, uint8_t max_retransmits) : name(std::move(n)), slots(window) {
    gp_link_config config{};
    config.tx = [](void* user, const uint8_t* bytes, size_t len) {
      static_cast<Endpoint*>(user)->out->put(bytes, len);
    };
    config.deliver = [](void* user, uint8_t type, uint8_t, const uint8_t* payload, size_t len) {
      auto* self = static_cast<Endpoint*>(user);
      self->delivered.push_back({type, Bytes(payload, payload + len)});
      if (self->echo_commands && (type & GP_RESPONSE_BIT) == 0) {
        EXPECT_EQ(gp_link_send(&self->link, static_cast<uint8_t>(type | GP_RESPONSE_BIT), payload, len,
                               self->now, nullptr),
                  GP_SEND_OK);
      }
    };
    config.on_state = [](void* user, gp_link_state state) {
      static_cast<Endpoint*>(user)->states.push_back(state);
    };
    config.user = this;
    config.tx_slots = slots.data();
    config.tx_slot_count = window;
    config.retransmit_timeout_ms = 20;
    config.max_retransmits = max_retransmits;
    config.hold_when_window_full = max_retransmits == 0;  // the MCU side answers commands
    gp_link_init(&link, &config);
  }
};

struct Pair : ::testing::Test {
  std::mt19937 rng{7};
  Line host_to_mcu, mcu_to_host;
  Endpoint host{"host", 4, 30};
  Endpoint mcu{"mcu", 4, 0};
  uint32_t now = 0;

  void SetUp() override {
    host_to_mcu.rng = &rng;
    mcu_to_host.rng = &rng;
    host.out = &host_to_mcu;
    mcu.out = &mcu_to_host;
  }
  // Moves bytes across in small chunks, polling both ends, for `ms` of simulated time.
  void run(uint32_t ms) {
    for (uint32_t t = 0; t < ms; ++t) {
      ++now;
      host.now = mcu.now = now;
      deliver_some(host_to_mcu, mcu);
      deliver_some(mcu_to_host, host);
      gp_link_poll(&host.link, now);
      gp_link_poll(&mcu.link, now);
    }
  }
  void deliver_some(Line& line, Endpoint& to) {
    // ~115 kbaud: about 12 bytes per millisecond.
    Bytes chunk;
    while (!line.bytes.empty() && chunk.size() < 12) {
      chunk.push_back(line.bytes.front());
      line.bytes.pop_front();
    }
    if (!chunk.empty()) gp_link_receive(&to.link, chunk.data(), chunk.size(), now);
  }
  void connect() {
    gp_link_connect(&host.link, 0xC0FFEE01u, now);
    run(50);
    ASSERT_EQ(gp_link_get_state(&host.link), GP_LINK_UP);
    ASSERT_EQ(gp_link_get_state(&mcu.link), GP_LINK_UP);
  }
  static Bytes numbered(uint32_t n) {
    Bytes p(4);
    gp_put_u32(p.data(), n);
    return p;
  }
};

TEST_F(Pair, HandshakeBringsBothEndsUp) {
  EXPECT_EQ(gp_link_send(&host.link, GP_MSG_IDENTIFY, nullptr, 0, now, nullptr), GP_SEND_NOT_UP);
  connect();
  EXPECT_EQ(host.states, (std::vector<gp_link_state>{GP_LINK_CONNECTING, GP_LINK_UP}));
  EXPECT_EQ(mcu.states, (std::vector<gp_link_state>{GP_LINK_UP}));
}

TEST_F(Pair, CommandsAreDeliveredExactlyOnceOverALossyLine) {
  mcu.echo_commands = true;
  connect();
  host_to_mcu.drop = mcu_to_host.drop = 0.02;
  host_to_mcu.corrupt = mcu_to_host.corrupt = 0.005;
  const uint32_t count = 400;
  uint32_t sent = 0;
  for (int guard = 0; guard < 200000 && (sent < count || host.delivered.size() < count); ++guard) {
    if (sent < count) {
      Bytes p = numbered(sent);
      if (gp_link_send(&host.link, GP_MSG_HEARTBEAT, p.data(), p.size(), now, nullptr) == GP_SEND_OK) ++sent;
    }
    run(1);
    ASSERT_NE(gp_link_get_state(&host.link), GP_LINK_FAILED);
  }
  ASSERT_EQ(mcu.delivered.size(), count);
  ASSERT_EQ(host.delivered.size(), count);
  for (uint32_t i = 0; i < count; ++i) {
    EXPECT_EQ(mcu.delivered[i].payload, numbered(i)) << "command " << i;
    EXPECT_EQ(host.delivered[i].type, GP_MSG_HEARTBEAT | GP_RESPONSE_BIT);
    EXPECT_EQ(host.delivered[i].payload, numbered(i)) << "response " << i;
  }
  const gp_link_counters* h = gp_link_get_counters(&host.link);
  const gp_link_counters* m = gp_link_get_counters(&mcu.link);
  EXPECT_GT(h->retransmits + m->retransmits, 0u);
  EXPECT_GT(h->crc_errors + m->crc_errors + h->framing_errors + m->framing_errors, 0u);
  EXPECT_GT(h->duplicates + m->duplicates + h->out_of_order + m->out_of_order, 0u);
}

TEST_F(Pair, WindowIsBounded) {
  connect();
  host_to_mcu.cut = true;  // nothing gets through, so nothing is acknowledged
  for (uint32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(gp_link_send(&host.link, GP_MSG_STOP, nullptr, 0, now, nullptr), GP_SEND_OK);
  }
  EXPECT_EQ(gp_link_send(&host.link, GP_MSG_STOP, nullptr, 0, now, nullptr), GP_SEND_WINDOW_FULL);
  EXPECT_EQ(gp_link_in_flight(&host.link), 4);
  host_to_mcu.cut = false;
  run(100);
  EXPECT_EQ(gp_link_in_flight(&host.link), 0);
  EXPECT_EQ(mcu.delivered.size(), 4u);
  Bytes big(GP_MAX_PAYLOAD + 1);
  EXPECT_EQ(gp_link_send(&host.link, GP_MSG_STOP, big.data(), big.size(), now, nullptr), GP_SEND_TOO_LONG);
}

TEST_F(Pair, DuplicateFrameIsAcknowledgedButNotDeliveredTwice) {
  connect();
  // Capture the exact bytes of one command, then replay them.
  host_to_mcu.cut = true;
  ASSERT_EQ(gp_link_send(&host.link, GP_MSG_TRIGGER, nullptr, 0, now, nullptr), GP_SEND_OK);
  host_to_mcu.cut = false;
  Bytes frame(GP_MAX_ENCODED_FRAME);
  gp_header h{GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_TRIGGER, GP_FLAG_RELIABLE};
  frame.resize(gp_frame_encode(&h, nullptr, 0, frame.data(), frame.size()));
  gp_link_receive(&mcu.link, frame.data(), frame.size(), now);
  gp_link_receive(&mcu.link, frame.data(), frame.size(), now);
  EXPECT_EQ(mcu.delivered.size(), 1u);
  EXPECT_EQ(gp_link_get_counters(&mcu.link)->duplicates, 1u);
  run(10);
  EXPECT_EQ(gp_link_in_flight(&host.link), 0) << "the re-sent ack covers the command";
}

TEST_F(Pair, FrameAheadOfSequenceIsDroppedUntilTheGapIsFilled) {
  connect();
  Bytes f0(GP_MAX_ENCODED_FRAME), f1(GP_MAX_ENCODED_FRAME);
  gp_header h0{GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_STOP, GP_FLAG_RELIABLE};
  gp_header h1{GP_PROTOCOL_VERSION_MAJOR, 1, 0, GP_MSG_TRIGGER, GP_FLAG_RELIABLE};
  f0.resize(gp_frame_encode(&h0, nullptr, 0, f0.data(), f0.size()));
  f1.resize(gp_frame_encode(&h1, nullptr, 0, f1.data(), f1.size()));
  gp_link_receive(&mcu.link, f1.data(), f1.size(), now);
  EXPECT_TRUE(mcu.delivered.empty());
  EXPECT_EQ(gp_link_get_counters(&mcu.link)->out_of_order, 1u);
  gp_link_receive(&mcu.link, f0.data(), f0.size(), now);
  gp_link_receive(&mcu.link, f1.data(), f1.size(), now);
  ASSERT_EQ(mcu.delivered.size(), 2u);
  EXPECT_EQ(mcu.delivered[0].type, GP_MSG_STOP);
  EXPECT_EQ(mcu.delivered[1].type, GP_MSG_TRIGGER);
}

TEST_F(Pair, RetransmittedResetDoesNotRestartTheSession) {
  connect();
  ASSERT_EQ(gp_link_send(&host.link, GP_MSG_STOP, nullptr, 0, now, nullptr), GP_SEND_OK);
  run(20);
  ASSERT_EQ(mcu.delivered.size(), 1u);
  const uint32_t resets = gp_link_get_counters(&mcu.link)->resets;
  Bytes reset(GP_MAX_ENCODED_FRAME);
  uint8_t nonce[4];
  gp_put_u32(nonce, 0xC0FFEE01u);
  gp_header h{GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_LINK_RESET, 0};
  reset.resize(gp_frame_encode(&h, nonce, 4, reset.data(), reset.size()));
  gp_link_receive(&mcu.link, reset.data(), reset.size(), now);
  EXPECT_EQ(gp_link_get_counters(&mcu.link)->resets, resets);
  ASSERT_EQ(gp_link_send(&host.link, GP_MSG_TRIGGER, nullptr, 0, now, nullptr), GP_SEND_OK);
  run(20);
  ASSERT_EQ(mcu.delivered.size(), 2u) << "seq 1 is still expected, not seq 0";
}

TEST_F(Pair, SilentPeerFailsTheLinkAndReconnectRecovers) {
  connect();
  mcu_to_host.cut = host_to_mcu.cut = true;
  ASSERT_EQ(gp_link_send(&host.link, GP_MSG_GET_STATUS, nullptr, 0, now, nullptr), GP_SEND_OK);
  run(20 * 35);
  EXPECT_EQ(gp_link_get_state(&host.link), GP_LINK_FAILED);
  EXPECT_EQ(gp_link_get_counters(&host.link)->retransmits, 30u);
  // The MCU reboots meanwhile: a fresh endpoint knows no session.
  const gp_link_config config = mcu.link.config;
  gp_link_init(&mcu.link, &config);
  mcu_to_host.cut = host_to_mcu.cut = false;
  gp_link_connect(&host.link, 0xC0FFEE02u, now);
  run(50);
  ASSERT_EQ(gp_link_get_state(&host.link), GP_LINK_UP);
  ASSERT_EQ(gp_link_send(&host.link, GP_MSG_GET_STATUS, nullptr, 0, now, nullptr), GP_SEND_OK);
  run(20);
  ASSERT_EQ(mcu.delivered.size(), 1u);
  EXPECT_EQ(mcu.delivered[0].type, GP_MSG_GET_STATUS);
}

TEST_F(Pair, EndpointWithoutSessionIgnoresReliableFrames) {
  Bytes f(GP_MAX_ENCODED_FRAME);
  gp_header h{GP_PROTOCOL_VERSION_MAJOR, 0, 0, GP_MSG_MOVE, GP_FLAG_RELIABLE};
  f.resize(gp_frame_encode(&h, nullptr, 0, f.data(), f.size()));
  gp_link_receive(&mcu.link, f.data(), f.size(), now);
  EXPECT_TRUE(mcu.delivered.empty());
  EXPECT_TRUE(mcu_to_host.bytes.empty()) << "no ack without a session";
}

TEST_F(Pair, PeerOfAnotherVersionIsCounted) {
  Bytes f(GP_MAX_ENCODED_FRAME);
  gp_header h{GP_PROTOCOL_VERSION_MAJOR + 1, 0, 0, GP_MSG_LINK_RESET_ACK, 0};
  uint8_t nonce[4] = {1, 0, 0, 0};
  f.resize(gp_frame_encode(&h, nonce, 4, f.data(), f.size()));
  gp_link_connect(&host.link, 1, now);
  gp_link_receive(&host.link, f.data(), f.size(), now);
  EXPECT_EQ(gp_link_get_state(&host.link), GP_LINK_CONNECTING);
  EXPECT_EQ(gp_link_get_counters(&host.link)->version_errors, 1u);
  EXPECT_EQ(host.link.last_bad_version, GP_PROTOCOL_VERSION_MAJOR + 1);
}

}  // namespace
