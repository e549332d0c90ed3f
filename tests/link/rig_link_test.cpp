// RigLink over a real pty pair against the loop-back peer (a separate process built on the same
// protocol library): identity, exactly-once execution over a lossy line, events, reconnect, and
// the refusals (other version, garbage, silence, port in use).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "link/rig_link.h"
#include "peer_process.h"

namespace goniocal::link {
namespace {

using namespace std::chrono_literals;
using goniocal::testing::PeerProcess;

LinkOptions fast_options() {
  LinkOptions o;
  o.connect_timeout = 1500ms;
  o.request_timeout = 3000ms;
  return o;
}

// fast_options() that collect the link's warnings instead of printing them.
LinkOptions collecting_warnings(std::vector<std::string>& warnings) {
  LinkOptions o = fast_options();
  o.on_warning = [&warnings](const std::string& w) { warnings.push_back(w); };
  return o;
}

ErrorKind kind_of_open_failure(const std::string& port, std::string* message, LinkOptions options = fast_options()) {
  try {
    RigLink::open(port, options);
  } catch (const Error& e) {
    *message = e.what();
    return e.kind();
  }
  return ErrorKind::internal;
}

TEST(RigLink, IdentifiesThePeer) {
  PeerProcess peer({});
  auto rig = RigLink::open(peer.pty(), fast_options());
  gp_identify_reply id = rig->identity();
  EXPECT_EQ(id.protocol_major, GP_PROTOCOL_VERSION_MAJOR);
  EXPECT_EQ(text_field(id.board_name, sizeof id.board_name), "loopback-peer");
  EXPECT_EQ(id.counts_per_rev[0], 1u << 20);
  EXPECT_EQ(id.message_table_hash, gp_message_table_hash());
  gp_status_reply s = rig->get_status();
  EXPECT_EQ(s.state, GP_STATE_UNHOMED);
  EXPECT_EQ(rig->heartbeat(0xDEADBEEF), 0xDEADBEEFu);
  EXPECT_EQ(rig->config_set(GP_PARAM_SETTLE_TIME_MS, 75), 75);
  EXPECT_EQ(rig->config_get(GP_PARAM_SETTLE_TIME_MS), 75);
}

TEST(RigLink, RefusedCommandNamesStatusAndField) {
  PeerProcess peer({});
  auto rig = RigLink::open(peer.pty(), fast_options());
  try {
    rig->move({GP_AXIS_MASK_ALL, GP_MOVE_ABSOLUTE, 0, {10, 10}});
    FAIL() << "MOVE before HOME was accepted";
  } catch (const CommandRefused& e) {
    EXPECT_EQ(e.status(), GP_STATUS_NOT_HOMED);
    EXPECT_EQ(e.kind(), ErrorKind::rig_fault);  // a rig condition (exit 7, "home first"), not bad data
  }
  try {
    rig->config_set(GP_PARAM_SETTLE_TIME_MS, -1);
    FAIL() << "a negative settle time was accepted";
  } catch (const CommandRefused& e) {
    EXPECT_EQ(e.status(), GP_STATUS_BAD_VALUE);
    EXPECT_NE(std::string(e.what()).find("field 'value'"), std::string::npos) << e.what();
  }
  try {
    rig->enter_bootloader();
    FAIL();
  } catch (const CommandRefused& e) {
    EXPECT_EQ(e.kind(), ErrorKind::incompatible);
  }
}

TEST(RigLink, EventsReachSubscribersAndTheQueue) {
  PeerProcess peer({});
  auto rig = RigLink::open(peer.pty(), fast_options());
  std::atomic<int> homed{0};
  int id = rig->subscribe([&homed](const Event& e) {
    if (e.type == GP_MSG_EVENT_HOMED) ++homed;
  });
  rig->home(GP_AXIS_MASK_ALL);
  ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_HOMED), 2s));
  ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_HOMED), 2s));
  rig->move({GP_AXIS_MASK_ALL, GP_MOVE_ABSOLUTE, GP_MOVE_TRIGGER_WHEN_SETTLED, {1000, -2000}});
  auto settled = rig->wait_event(is_type(GP_MSG_EVENT_SETTLED), 2s);
  ASSERT_TRUE(settled);
  EXPECT_EQ(std::get<gp_settled_event>(settled->data).encoder[1], -2000);
  auto triggered = rig->wait_event(is_type(GP_MSG_EVENT_TRIGGERED), 2s);
  ASSERT_TRUE(triggered);
  EXPECT_EQ(std::get<gp_triggered_event>(triggered->data).trigger_count, 1u);
  EXPECT_EQ(std::get<gp_triggered_event>(triggered->data).encoder[0], 1000);
  EXPECT_EQ(homed.load(), 2);
  rig->unsubscribe(id);
  EXPECT_FALSE(rig->wait_event(is_type(GP_MSG_EVENT_FAULT), 50ms));
}

TEST(RigLink, LossyLineLosesNoCommandAndRunsNoneTwice) {
  PeerProcess peer({"--drop", "0.01", "--corrupt", "0.005", "--seed", "11", "--move-ms", "2"});
  LinkOptions options = fast_options();
  options.connect_timeout = 5000ms;
  auto rig = RigLink::open(peer.pty(), options);
  rig->home(GP_AXIS_MASK_ALL);
  ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_HOMED), 5s));
  ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_HOMED), 5s));
  const int moves = 60, triggers = 20;
  for (int i = 0; i < moves; ++i) {
    rig->move({1, GP_MOVE_RELATIVE, 0, {1, 0}});  // +1 count: a repeat would show in the sum
    auto settled = rig->wait_event(is_type(GP_MSG_EVENT_SETTLED), 5s);
    ASSERT_TRUE(settled) << "move " << i;
    ASSERT_EQ(std::get<gp_settled_event>(settled->data).encoder[0], i + 1);
  }
  for (int i = 0; i < triggers; ++i) rig->trigger();
  gp_status_reply s = rig->get_status();
  EXPECT_EQ(s.commanded[0], moves);
  EXPECT_EQ(s.trigger_count, static_cast<uint32_t>(triggers));
  for (int i = 0; i < triggers; ++i) {
    auto t = rig->wait_event(is_type(GP_MSG_EVENT_TRIGGERED), 5s);
    ASSERT_TRUE(t);
    EXPECT_EQ(std::get<gp_triggered_event>(t->data).trigger_count, static_cast<uint32_t>(i + 1));
  }
  LinkHealth h = rig->health();
  // The line really was lossy in both directions.
  EXPECT_GT(h.host.retransmits + s.retransmits, 0u);
  EXPECT_GT(h.host.crc_errors + h.host.framing_errors + s.crc_errors + s.framing_errors, 0u);
}

TEST(RigLink, ReconnectsWhenThePortVanishesAndComesBack) {
  const std::string path = goniocal::testing::temp_path("vanish");
  PeerProcess peer({"--link", path, "--vanish-after-ms", "400", "--return-after-ms", "400"});
  LinkOptions options = fast_options();
  options.reconnect_interval = 50ms;
  options.request_timeout = 1500ms;
  auto rig = RigLink::open(path, options);
  EXPECT_EQ(rig->get_status().state, GP_STATE_UNHOMED);
  peer.next_pty();  // the second pty exists: the first one vanished before it
  // Queries are repeated across the reconnect, so this succeeds on the new pty.
  gp_status_reply s = rig->get_status();
  EXPECT_EQ(s.trigger_count, 0u);
  LinkHealth h = rig->health();
  EXPECT_GE(h.reconnects, 1);
  EXPECT_GE(h.sessions, 2);
  EXPECT_TRUE(h.connected);
}

TEST(RigLink, SendsHeartbeatsOnlyWhenAsked) {
  PeerProcess peer({});
  LinkOptions options = fast_options();
  auto quiet = RigLink::open(peer.pty(), options);
  const uint32_t before = quiet->health().host.frames_sent;
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(quiet->health().host.frames_sent, before) << "an idle link sends nothing";
  quiet.reset();
  options.heartbeat_interval = 50ms;
  auto beating = RigLink::open(peer.pty(), options);
  const gp_link_counters start = beating->health().host;
  // Eventually three more frames each way, with no request from us (a generous bound, not a
  // speed check).
  gp_link_counters now = start;
  for (int i = 0; i < 500 && (now.frames_sent - start.frames_sent < 3 || now.frames_received - start.frames_received < 3); ++i) {
    std::this_thread::sleep_for(10ms);
    now = beating->health().host;
  }
  EXPECT_GE(now.frames_sent - start.frames_sent, 3u);
  EXPECT_GE(now.frames_received - start.frames_received, 3u) << "the rig answers them";
  EXPECT_EQ(beating->get_status().state, GP_STATE_UNHOMED) << "requests still match their replies";
}

TEST(RigLink, RefusesAnotherProtocolVersionInIdentify) {
  PeerProcess peer({"--protocol-major", "2"});
  std::string message;
  EXPECT_EQ(kind_of_open_failure(peer.pty(), &message), ErrorKind::incompatible);
  const std::string minor = std::to_string(GP_PROTOCOL_VERSION_MINOR);
  EXPECT_NE(message.find("speaks protocol version 2." + minor + ", this host speaks 1." + minor), std::string::npos)
      << message;
}

TEST(RigLink, WarnsOnceWhenTheRigSpeaksAnOlderMinorVersionAndDecodesItsShorterReplies) {
  PeerProcess peer({"--protocol-minor", "0"});
  std::vector<std::string> warnings;
  auto rig = RigLink::open(peer.pty(), collecting_warnings(warnings));
  EXPECT_EQ(rig->identity().protocol_minor, 0);
  EXPECT_EQ(rig->identity().link_window, 0) << "1.0 sends no link_window (this peer's is 8)";
  gp_status_reply s = rig->get_status();  // 53 bytes, not 73: accepted from a 1.0 rig
  EXPECT_EQ(s.state, GP_STATE_UNHOMED);
  EXPECT_EQ(s.target[0], 0);
  (void)rig->identify();  // a second IDENTIFY is no second warning
  ASSERT_EQ(warnings.size(), 1u) << "the minor version (this peer announces this build's table hash)";
  EXPECT_NE(warnings[0].find("speaks protocol 1.0, this host 1." + std::to_string(GP_PROTOCOL_VERSION_MINOR)),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("no axis targets"), std::string::npos) << warnings[0];
  EXPECT_EQ(rig->warnings(), warnings);
}

TEST(RigLink, WarnsWhenTheMessageTableHashDiffersAndNamesBothHashes) {
  PeerProcess peer({"--message-table-hash", "12ab34cd"});
  std::vector<std::string> warnings;
  auto rig = RigLink::open(peer.pty(), collecting_warnings(warnings));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("hash 0x12AB34CD"), std::string::npos) << warnings[0];
  char own[16];
  std::snprintf(own, sizeof own, "0x%08X", static_cast<unsigned>(gp_message_table_hash()));
  EXPECT_NE(warnings[0].find(own), std::string::npos) << warnings[0];
  EXPECT_EQ(rig->get_status().state, GP_STATE_UNHOMED) << "a warning, not a refusal";
}

TEST(RigLink, NoWarningForTheSameBuild) {
  PeerProcess peer({});
  std::vector<std::string> warnings;
  auto rig = RigLink::open(peer.pty(), collecting_warnings(warnings));
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(rig->identity().link_window, 8);
}

TEST(RigLink, RefusesAnotherProtocolVersionInFrames) {
  PeerProcess peer({"--header-version", "3"});
  std::string message;
  EXPECT_EQ(kind_of_open_failure(peer.pty(), &message), ErrorKind::incompatible);
  EXPECT_NE(message.find("protocol version 3"), std::string::npos) << message;
}

TEST(RigLink, PeerAnsweringGarbageIsACommunicationError) {
  PeerProcess peer({"--garbage"});
  std::string message;
  EXPECT_EQ(kind_of_open_failure(peer.pty(), &message), ErrorKind::communication);
  EXPECT_NE(message.find("answers garbage"), std::string::npos) << message;
}

TEST(RigLink, SilentPeerIsACommunicationError) {
  PeerProcess peer({"--silent"});
  std::string message;
  LinkOptions options = fast_options();
  options.connect_timeout = 500ms;
  EXPECT_EQ(kind_of_open_failure(peer.pty(), &message, options), ErrorKind::communication);
  EXPECT_NE(message.find("no answer"), std::string::npos) << message;
}

TEST(RigLink, PortInUseIsADeviceError) {
  PeerProcess peer({});
  auto rig = RigLink::open(peer.pty(), fast_options());
  std::string message;
  EXPECT_EQ(kind_of_open_failure(peer.pty(), &message), ErrorKind::device);
  EXPECT_NE(message.find("in use"), std::string::npos) << message;
  EXPECT_EQ(rig->get_status().state, GP_STATE_UNHOMED) << "the first user is not disturbed";
}

TEST(RigLink, MissingPortIsADeviceError) {
  std::string message;
  EXPECT_EQ(kind_of_open_failure("/dev/goniocal-no-such-port", &message), ErrorKind::device);
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
}

// An event reaches wait_event only once every subscriber has seen it: a waiter that takes a
// TRIGGERED from the queue can rely on the frame accounting's subscriber having counted it. The
// subscriber is slow on purpose, so that a queue filled before the subscribers ran is caught.
TEST(RigLink, SubscribersSeeAnEventBeforeTheQueueHandsItOut) {
  PeerProcess peer({});
  auto rig = RigLink::open(peer.pty(), fast_options());
  std::atomic<uint32_t> seen{0};
  rig->subscribe([&](const Event& e) {
    if (e.type != GP_MSG_EVENT_TRIGGERED) return;
    std::this_thread::sleep_for(50ms);
    seen = std::get<gp_triggered_event>(e.data).trigger_count;
  });
  for (uint32_t n = 1; n <= 3; ++n) {
    rig->trigger();
    auto event = rig->wait_event(is_type(GP_MSG_EVENT_TRIGGERED), 5000ms);
    ASSERT_TRUE(event);
    EXPECT_EQ(std::get<gp_triggered_event>(event->data).trigger_count, n);
    EXPECT_EQ(seen.load(), n) << "the queue handed out trigger " << n << " before the subscriber saw it";
  }
}

}  // namespace
}  // namespace goniocal::link
