// The transports on real parts: pty pairs, a TCP socket on loopback, and libserialport's listing
// of this machine's serial ports (opening one through libserialport: serialport_shim_test.cpp).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "io/error.h"
#include "transport/transport.h"

namespace goniocal::transport {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<uint8_t>;

ErrorKind kind_of(const std::function<void()>& f, std::string* message) {
  try {
    f();
  } catch (const Error& e) {
    *message = e.what();
    return e.kind();
  }
  return ErrorKind::internal;
}

struct PtyPair {
  int master = -1;
  std::string slave;
  PtyPair() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master);
    unlockpt(master);
    slave = ptsname(master);
  }
  ~PtyPair() {
    if (master >= 0) ::close(master);
  }
};

Bytes read_exactly(Transport& t, size_t n) {
  Bytes got;
  for (int i = 0; i < 100 && got.size() < n; ++i) {
    Bytes buf(n - got.size());
    size_t k = t.read(buf, 20ms);
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<long>(k));
  }
  return got;
}

TEST(PtyTransport, CarriesEveryByteValueBothWays) {
  PtyPair pair;
  ASSERT_TRUE(is_pty(pair.slave));
  auto t = open_transport(pair.slave);
  EXPECT_EQ(t->description(), "pty " + pair.slave);
  Bytes all(256);
  for (int i = 0; i < 256; ++i) all[i] = static_cast<uint8_t>(i);
  t->write(all);
  Bytes got(256);
  size_t n = 0;
  for (int i = 0; i < 100 && n < 256; ++i) {
    ssize_t k = ::read(pair.master, got.data() + n, 256 - n);
    if (k > 0) n += static_cast<size_t>(k);
    else std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(got, all) << "the raw mode must not translate CR/LF or eat control characters";
  ASSERT_EQ(::write(pair.master, all.data(), all.size()), 256);
  EXPECT_EQ(read_exactly(*t, 256), all);
  Bytes none(8);
  EXPECT_EQ(t->read(none, 10ms), 0u) << "a quiet line times out with 0 bytes";
}

TEST(PtyTransport, VanishedMasterIsADeviceError) {
  auto pair = std::make_unique<PtyPair>();
  auto t = open_transport(pair->slave);
  pair.reset();  // the peer goes away
  std::string message;
  Bytes buf(8);
  EXPECT_EQ(kind_of([&] { t->read(buf, 200ms); }, &message), ErrorKind::device);
  EXPECT_NE(message.find("vanished"), std::string::npos) << message;
}

TEST(PtyTransport, SecondOpenIsRefusedAsInUse) {
  PtyPair pair;
  auto first = open_transport(pair.slave);
  std::string message;
  EXPECT_EQ(kind_of([&] { open_transport(pair.slave); }, &message), ErrorKind::device);
  EXPECT_NE(message.find("in use"), std::string::npos) << message;
}

TEST(OpenTransport, MissingPortAndBadNames) {
  std::string message;
  EXPECT_EQ(kind_of([] { open_transport("/dev/goniocal-missing"); }, &message), ErrorKind::device);
  EXPECT_NE(message.find("/dev/goniocal-missing does not exist"), std::string::npos) << message;
  EXPECT_EQ(kind_of([] { open_transport("serial:/dev/goniocal-missing"); }, &message), ErrorKind::device);
  EXPECT_EQ(kind_of([] { open_transport("tcp://nohostport"); }, &message), ErrorKind::usage);
  EXPECT_EQ(kind_of([] { open_transport(""); }, &message), ErrorKind::usage);
  EXPECT_EQ(kind_of([] { parse_parity("mark"); }, &message), ErrorKind::usage);
  EXPECT_EQ(kind_of([] { parse_flow_control("dtr"); }, &message), ErrorKind::usage);
  EXPECT_EQ(parse_flow_control("rtscts"), FlowControl::rts_cts);
}

TEST(SerialPortTransport, LibserialportRefusesAPtyWithAClearMessage) {
  // The serial: prefix forces the path real ports take; libserialport 0.1.1 cannot open ptys.
  PtyPair pair;
  std::string message;
  EXPECT_EQ(kind_of([&] { open_transport("serial:" + pair.slave); }, &message), ErrorKind::device);
  EXPECT_NE(message.find("libserialport"), std::string::npos) << message;
  EXPECT_NE(message.find("pseudo-terminal"), std::string::npos) << message;
}

TEST(SerialPortTransport, ListsThisMachinesPortsButNoPty) {
  // Opening, settings and the lock are tested on a pty through libserialport under the shim
  // (serialport_shim_test.cpp): every machine has ptys, not every machine has a serial port.
  for (const PortInfo& p : list_serial_ports()) {
    EXPECT_FALSE(p.name.empty());
    EXPECT_TRUE(p.kind == "usb" || p.kind == "native" || p.kind == "bluetooth") << p.kind;
    if (p.kind == "usb") {
      EXPECT_TRUE(p.usb_vid.has_value());
    }
    EXPECT_FALSE(is_pty(p.name)) << "libserialport never lists ptys";
  }
}

TEST(TcpTransport, RoundTripAndClosedPeer) {
  int server = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(server, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(server, 1), 0);
  socklen_t len = sizeof addr;
  ::getsockname(server, reinterpret_cast<sockaddr*>(&addr), &len);
  const std::string port = std::to_string(ntohs(addr.sin_port));
  auto t = open_transport("tcp://127.0.0.1:" + port);
  EXPECT_EQ(t->description(), "tcp 127.0.0.1:" + port);
  int conn = ::accept(server, nullptr, nullptr);
  ASSERT_GE(conn, 0);
  Bytes hello = {0x00, 0x01, 0xFF, 0x00};
  t->write(hello);
  Bytes got(4);
  ASSERT_EQ(::recv(conn, got.data(), 4, MSG_WAITALL), 4);
  EXPECT_EQ(got, hello);
  ASSERT_EQ(::send(conn, hello.data(), 4, 0), 4);
  EXPECT_EQ(read_exactly(*t, 4), hello);
  ::close(conn);
  std::string message;
  Bytes buf(4);
  EXPECT_EQ(kind_of([&] { t->read(buf, 500ms); }, &message), ErrorKind::device);
  ::close(server);
  // Nothing listens there any more.
  EXPECT_EQ(kind_of([&] { open_transport("tcp://127.0.0.1:" + port); }, &message), ErrorKind::device);
  EXPECT_NE(message.find("nothing listens"), std::string::npos) << message;
}

}  // namespace
}  // namespace goniocal::transport
