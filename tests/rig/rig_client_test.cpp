// rig::RigClient over the loop-back peer: the one place counts become degrees and ticks become
// seconds, the decoded identity, and the wait for a trigger skipping older ones.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

#include "link/rig_link.h"
#include "peer_process.h"
#include "rig/rig_client.h"

namespace goniocal::rig {
namespace {

using namespace std::chrono_literals;
using goniocal::testing::PeerProcess;

std::unique_ptr<RigClient> connect(const PeerProcess& peer) {
  link::LinkOptions o;
  o.connect_timeout = 1500ms;
  o.request_timeout = 3000ms;
  return RigClient::open(peer.pty(), o);
}

TEST(RigClient, ConvertsCountsAndTicksWithTheRigsIdentity) {
  PeerProcess peer({});
  auto rig = connect(peer);  // the peer: 2^20 counts per revolution, a 1 MHz tick
  EXPECT_DOUBLE_EQ(rig->counts_to_deg(kPsi, 1 << 18), 90.0);
  EXPECT_EQ(rig->deg_to_counts(kPsi, -90.0), -(1 << 18));
  EXPECT_EQ(rig->deg_to_counts(kPhi, rig->counts_to_deg(kPhi, 12345)), 12345);
  EXPECT_DOUBLE_EQ(rig->counts_to_deg(kPsi, 0.5), 0.5 * 360.0 / (1 << 20)) << "a mean of counts keeps its fraction";
  EXPECT_DOUBLE_EQ(rig->ticks_to_s(1500000), 1.5);
  EXPECT_THROW(rig->deg_to_counts(kPsi, 1e12), Error);
}

TEST(RigClient, DecodesTheIdentity) {
  PeerProcess peer({});
  auto rig = connect(peer);
  const RigIdentity& id = rig->info();
  EXPECT_EQ(id.board, "loopback-peer");
  EXPECT_EQ(id.firmware_version, "loopback-1");
  EXPECT_EQ(id.protocol_version, std::to_string(GP_PROTOCOL_VERSION_MAJOR) + "." +
                                     std::to_string(GP_PROTOCOL_VERSION_MINOR));
  EXPECT_EQ(id.mcu_id.substr(0, 4), "a0a1");
  EXPECT_TRUE(id.message_table_matches);
  ASSERT_EQ(id.axes.size(), 2u);
  EXPECT_EQ(id.axes[0].counts_per_rev, 1u << 20);
  EXPECT_DOUBLE_EQ(id.axes[1].soft_limit_max_deg, rig->counts_to_deg(kPhi, id.axes[1].soft_limit_max_counts));
}

TEST(RigClient, TriggerReturnsItsOwnTriggerAndTheSubscriberHasCountedIt) {
  PeerProcess peer({});
  auto rig = connect(peer);
  std::atomic<uint32_t> counted{0};
  rig->subscribe([&](const RigEvent& e) {
    if (e.triggered) counted = e.triggered->trigger_count;
  });
  for (uint32_t n = 1; n <= 3; ++n) {
    const Triggered t = rig->trigger();
    EXPECT_EQ(t.trigger_count, n);
    EXPECT_EQ(counted.load(), n);
  }
  EXPECT_EQ(rig->status().trigger_count, 3u);
}

}  // namespace
}  // namespace goniocal::rig
