// goniocal-emulator takes a whole window of maximal frames written at once (SPEC.md 5.3): the
// host's frames go through the real pty in one write(); every command is answered without the
// host having to retransmit anything (before the fix, bytes beyond 512 were lost).
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <string>
#include <vector>

#include "emulator_process.h"

extern "C" {
#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
}

namespace goniocal::emulator_test {
namespace {

using Clock = std::chrono::steady_clock;

struct RawHost {
  int fd = -1;
  gp_link link{};
  gp_tx_slot slots[GP_LINK_MAX_WINDOW]{};
  std::vector<uint8_t> out;  // what the endpoint wants written, sent by flush()
  std::set<uint32_t> tokens;  // HEARTBEAT replies seen
  Clock::time_point epoch = Clock::now();

  uint32_t now_ms() const {
    return static_cast<uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - epoch).count());
  }
  void flush() {  // one write() for everything queued
    size_t at = 0;
    while (at < out.size()) {
      const ssize_t n = ::write(fd, out.data() + at, out.size() - at);
      ASSERT_GT(n, 0);
      at += static_cast<size_t>(n);
    }
    out.clear();
  }
  void pump(int ms) {
    const auto until = Clock::now() + std::chrono::milliseconds(ms);
    while (Clock::now() < until) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 5) > 0) {
        uint8_t buf[1024];
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n > 0) gp_link_receive(&link, buf, static_cast<size_t>(n), now_ms());
      }
      gp_link_poll(&link, now_ms());
      flush();
    }
  }
};

TEST(EmulatorWindow, AWholeWindowOfMaximalFramesInOneWriteIsEveryOneAnswered) {
  EmulatorProcess emulator;
  RawHost host;
  host.fd = ::open(emulator.pty().c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(host.fd, 0) << emulator.pty();
  termios t{};
  ASSERT_EQ(::tcgetattr(host.fd, &t), 0);
  ::cfmakeraw(&t);
  ASSERT_EQ(::tcsetattr(host.fd, TCSANOW, &t), 0);

  constexpr uint8_t kWindow = 8;  // the MCU's own window (IDENTIFY link_window): none is held
  gp_link_config c{};
  c.tx = [](void* u, const uint8_t* b, size_t n) {
    auto* h = static_cast<RawHost*>(u);
    h->out.insert(h->out.end(), b, b + n);
  };
  c.deliver = [](void* u, uint8_t type, uint8_t, const uint8_t* p, size_t n) {
    if (type != (GP_MSG_HEARTBEAT | GP_RESPONSE_BIT) || n < 7 || p[1] != GP_STATUS_OK) return;
    static_cast<RawHost*>(u)->tokens.insert(gp_get_u32(p + 3));
  };
  c.user = &host;
  c.tx_slots = host.slots;
  c.tx_slot_count = kWindow;
  c.retransmit_timeout_ms = 2000;  // real ms: a slow machine does not retransmit; a lost frame does
  gp_link_init(&host.link, &c);
  gp_link_connect(&host.link, 0x77170001u, host.now_ms());
  host.flush();
  for (int i = 0; i < 200 && gp_link_get_state(&host.link) != GP_LINK_UP; ++i) host.pump(10);
  ASSERT_EQ(gp_link_get_state(&host.link), GP_LINK_UP);

  // Maximal frames: HEARTBEAT with a 128-byte payload (the token, then bytes a 1.x MCU ignores);
  // 0x00-free filler keeps each encoded frame at its longest, 140 bytes with delimiters.
  const uint32_t retransmits_before = host.link.counters.retransmits;
  for (uint32_t token = 1; token <= kWindow; ++token) {
    uint8_t payload[GP_MAX_PAYLOAD];
    for (size_t i = 0; i < sizeof payload; ++i) payload[i] = static_cast<uint8_t>(0x41 + i % 26);
    gp_put_u32(payload, 0x01010100u + token);
    ASSERT_EQ(gp_link_send(&host.link, GP_MSG_HEARTBEAT, payload, sizeof payload, host.now_ms(), nullptr), GP_SEND_OK);
  }
  ASSERT_GE(host.out.size(), kWindow * 139u);
  host.flush();  // 8 x 140 bytes in one write
  for (int i = 0; i < 1000 && host.tokens.size() < kWindow; ++i) host.pump(10);
  EXPECT_EQ(host.tokens.size(), kWindow) << "every command of the window answered";
  EXPECT_EQ(host.link.counters.retransmits - retransmits_before, 0u) << "a frame was lost in the emulator";
  ::close(host.fd);
}

}  // namespace
}  // namespace goniocal::emulator_test
