// The host's side of a hardware-in-the-loop test: a RigClient on the emulator's pty, the plant's
// state from the control socket, and waiting for the rig's FAULT event.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "emulator_process.h"
#include "rig/rig_client.h"

namespace goniocal::emulator_test {

inline std::unique_ptr<rig::RigClient> connect(const EmulatorProcess& emulator) {
  link::LinkOptions options;
  options.connect_timeout = std::chrono::milliseconds(5000);
  return rig::RigClient::open(emulator.pty(), options);
}

// The control socket's `status`: true angles, motor steps, link state, injection counts.
inline nlohmann::json plant(const EmulatorProcess& emulator) {
  const std::string reply = emulator.control("status");
  EXPECT_EQ(reply.rfind("ok ", 0), 0u) << reply;
  return nlohmann::json::parse(reply.substr(3));
}

// Waits for the next FAULT event (skipping others).
inline std::optional<rig::FaultReport> wait_fault(rig::RigClient& rig,
                                                  std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto event = rig.next_event(std::chrono::milliseconds(100));
    if (event && event->fault) return event->fault;
  }
  return std::nullopt;
}

}  // namespace goniocal::emulator_test
