// libserialport's open (settings, exclusive use) and RigLink through it, the path real serial
// ports take, on a pty (the loop-back peer's for the link). Runs under LD_PRELOAD of
// tests/cli/serialport_shim.c (see CMakeLists.txt), which lets libserialport open the pty under
// the name /dev/ttyGONIOCAL0.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io/error.h"
#include "link/rig_link.h"
#include "peer_process.h"
#include "transport/transport.h"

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

// Why opening `name` fails: the message of the device error it throws ("" when it opens).
std::string open_failure(const std::string& name, const transport::SerialSettings& settings) {
  try {
    transport::open_serial_port(name, settings);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::device) << e.what();
    return e.what();
  }
  return "";
}

TEST(SerialPortTransport, OpensWithSettingsIsExclusiveAndAFailedOpenReleasesThePort) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string name = pointing_shim_at(::ptsname(master)).substr(std::string("serial:").size());
  transport::SerialSettings settings;
  settings.baud = 57600;  // parity none: even parity on a pty gets "Invalid argument"
  auto t = transport::open_serial_port(name, settings);
  EXPECT_EQ(t->description(), "serial " + name);
  std::vector<uint8_t> buf(16);
  EXPECT_EQ(t->read(buf, 20ms), 0u) << "a quiet line times out with 0 bytes";
  const std::string second = open_failure(name, settings);
  EXPECT_NE(second.find("in use"), std::string::npos) << second;
  settings.data_bits = 9;  // libserialport refuses it: the settings' error path
  t.reset();
  const std::string refused = open_failure(name, settings);
  EXPECT_NE(refused.find("cannot set data bits on " + name), std::string::npos) << refused;
  settings.data_bits = 8;
  EXPECT_EQ(open_failure(name, settings), "") << "the failed open released the port";
  ::close(master);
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
