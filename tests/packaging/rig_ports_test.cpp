// The rigs the udev rule names (/dev/goniocal-rig-SERIAL, packaging/udev/60-goniocal-rig.rules)
// and `--port auto`, on a directory of real links to real pseudo-terminals standing in for /dev.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "child_process.h"
#include "io/error.h"
#include "transport/transport.h"

namespace goniocal {
namespace {

namespace fs = std::filesystem;

// A pseudo-terminal pair, as a USB serial bridge's tty stands for a device node here.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    EXPECT_GE(master, 0);
    EXPECT_EQ(grantpt(master), 0);
    EXPECT_EQ(unlockpt(master), 0);
    slave = ptsname(master);
  }
  ~Pty() { ::close(master); }
};

ErrorKind kind_of_auto(const fs::path& dev, std::string& message) {
  try {
    transport::resolve_port("auto", dev);
  } catch (const Error& e) {
    message = e.what();
    return e.kind();
  }
  return ErrorKind::internal;
}

TEST(RigPorts, OneRigIsFoundByItsSerialLinkAndAutoTakesIt) {
  testing::TempDir dev;
  Pty bridge;
  fs::create_symlink(bridge.slave, dev / "goniocal-rig-FT5XYZ");
  fs::create_symlink(bridge.slave, dev / "goniocal-rig");  // the rule's second link, to the same port
  fs::create_symlink(bridge.slave, dev / "ttyACM-other");  // not the rule's
  const auto rigs = transport::rig_ports(dev.path());
  ASSERT_EQ(rigs.size(), 1u);
  EXPECT_EQ(rigs[0].link, (dev / "goniocal-rig-FT5XYZ").string());
  EXPECT_EQ(rigs[0].device, fs::canonical(bridge.slave).string());
  EXPECT_EQ(transport::resolve_port("auto", dev.path()), (dev / "goniocal-rig-FT5XYZ").string());
  EXPECT_EQ(transport::resolve_port("/dev/ttyUSB3", dev.path()), "/dev/ttyUSB3") << "a named port is kept";
}

TEST(RigPorts, ABridgeWithoutASerialNumberHasOnlyThePlainLink) {
  testing::TempDir dev;
  Pty bridge;
  fs::create_symlink(bridge.slave, dev / "goniocal-rig");
  EXPECT_EQ(transport::resolve_port("auto", dev.path()), (dev / "goniocal-rig").string());
}

TEST(RigPorts, NoRigIsADeviceErrorThatSaysWhatIsMissing) {
  testing::TempDir dev;
  Pty unplugged;
  const std::string gone = (dev / "ttyUSB9").string();
  fs::create_symlink(gone, dev / "goniocal-rig-GONE");  // a link udev has not removed yet, to nothing
  fs::create_symlink(unplugged.slave, dev / "goniocal-rigging");  // a name that only starts alike
  EXPECT_TRUE(transport::rig_ports(dev.path()).empty());
  std::string message;
  EXPECT_EQ(kind_of_auto(dev.path(), message), ErrorKind::device) << message;
  EXPECT_NE(message.find("--port auto: no rig found: no " + (dev / "goniocal-rig-*").string()), std::string::npos)
      << message;
  EXPECT_NE(message.find("udev rule"), std::string::npos) << message;
}

TEST(RigPorts, SeveralRigsAreAUsageErrorListingEach) {
  testing::TempDir dev;
  Pty a, b;
  fs::create_symlink(a.slave, dev / "goniocal-rig-AAA");
  fs::create_symlink(b.slave, dev / "goniocal-rig-BBB");
  fs::create_symlink(b.slave, dev / "goniocal-rig");
  const auto rigs = transport::rig_ports(dev.path());
  ASSERT_EQ(rigs.size(), 2u);
  EXPECT_EQ(rigs[0].link, (dev / "goniocal-rig-AAA").string());
  EXPECT_EQ(rigs[1].link, (dev / "goniocal-rig-BBB").string());
  std::string message;
  EXPECT_EQ(kind_of_auto(dev.path(), message), ErrorKind::usage) << message;
  EXPECT_NE(message.find("2 rigs found: " + (dev / "goniocal-rig-AAA").string() + " (" +
                         fs::canonical(a.slave).string() + "), " + (dev / "goniocal-rig-BBB").string()),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace goniocal
