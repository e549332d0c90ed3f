// RigLink through libserialport, the path real serial ports take, against the loop-back peer on
// a pty. Runs under LD_PRELOAD of tests/cli/serialport_shim.c (see CMakeLists.txt), which lets
// libserialport open the pty under the name /dev/ttyGONIOCAL0.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "link/rig_link.h"
#include "peer_process.h"

namespace goniocal::link {
namespace {

using namespace std::chrono_literals;
using goniocal::testing::PeerProcess;

constexpr const char* shim_port = "/dev/ttyGONIOCAL0";

std::string pointing_shim_at(const std::string& target) {
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload == nullptr || std::string(preload).find("serialport_shim") == std::string::npos) {
    ADD_FAILURE() << "run this test with LD_PRELOAD=<libgoniocal_serialport_shim.so>";
  }
  ::setenv("GONIOCAL_SHIM_PORT", shim_port, 1);
  ::setenv("GONIOCAL_SHIM_TARGET", target.c_str(), 1);
  return std::string("serial:") + shim_port;
}

TEST(SerialPortLink, CommandsRunExactlyOnceOverALossyLine) {
  PeerProcess peer({"--drop", "0.01", "--corrupt", "0.005", "--seed", "21", "--move-ms", "2"});
  LinkOptions options;
  options.connect_timeout = 5000ms;
  options.serial.baud = 230400;
  auto rig = RigLink::open(pointing_shim_at(peer.pty()), options);
  EXPECT_EQ(text_field(rig->identity().board_name, GP_TEXT_FIELD_SIZE), "loopback-peer");
  rig->home(GP_AXIS_MASK_ALL);
  ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_HOMED), 5s));
  for (int i = 0; i < 30; ++i) {
    rig->move({2, GP_MOVE_RELATIVE, 0, {0, -1}});
    ASSERT_TRUE(rig->wait_event(is_type(GP_MSG_EVENT_SETTLED), 5s)) << "move " << i;
  }
  EXPECT_EQ(rig->get_status().commanded[1], -30);
}

TEST(SerialPortLink, ReconnectsWhenThePortVanishesAndComesBack) {
  const std::string path = goniocal::testing::temp_path("vanish");
  PeerProcess peer({"--link", path, "--vanish-after-ms", "400", "--return-after-ms", "400"});
  LinkOptions options;
  options.reconnect_interval = 50ms;
  options.request_timeout = 1500ms;
  auto rig = RigLink::open(pointing_shim_at(path), options);
  EXPECT_EQ(rig->get_status().state, GP_STATE_UNHOMED);
  peer.next_pty();
  EXPECT_EQ(rig->get_status().trigger_count, 0u);
  EXPECT_GE(rig->health().reconnects, 1);
}

}  // namespace
}  // namespace goniocal::link
