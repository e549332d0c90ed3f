// The emulator's inside, shared by its files (not part of its interface):
//   emulator.cpp          construction, the serial byte path, the flash, the paced loop
//   emulator_control.cpp  the control language (injection and status commands) and its queue
// The endpoints (endpoints.h) and the link faults (link_faults.h) are parts of their own.
#pragma once

#include <atomic>
#include <cstdio>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "emulator.h"
#include "endpoints.h"
#include "flashed_chip.h"
#include "link_faults.h"

extern "C" {
#include "goniocal/protocol/wire.h"
}

namespace goniocal::sim {

double real_seconds();  // a monotonic wall clock, seconds

struct Emulator::Impl {
  explicit Impl(const EmulatorOptions& o) : options(o), faults(o.seed) {}

  EmulatorOptions options;
  sim_board board{};
  RawPty pty;
  int tcp_listen = -1, tcp_client = -1, bound_port = -1;
  std::unique_ptr<ControlServer> control;
  FILE* ground_truth = nullptr;
  std::vector<TriggerHook> hooks;
  std::vector<std::pair<std::string, CommandHandler>> extra_commands;  // usage, handler
  std::atomic<bool> stopping{false};
  std::atomic<bool> running{false};
  std::mutex queue_mutex;
  // Commands from other threads, each with the promise of its reply.
  std::vector<std::pair<std::string, std::shared_ptr<std::promise<std::string>>>> queued;
  std::thread::id loop_thread;
  std::multimap<uint64_t, std::string> scheduled;     // virtual tick -> command
  std::multimap<double, std::string> scheduled_real;  // real seconds since start -> command
  const double started_real = real_seconds();
  LinkFaults faults;
  LinkFaults::Direction to_host, to_firmware;
  // The plant's injections, by kind, for `status` (the link's are counted by `faults`).
  std::map<std::string, uint64_t> injected;
  std::deque<uint8_t> uart_rx;     // host bytes on their way into the firmware's receive ring
  uint64_t last_rx_tick = 0;       // virtual time the firmware last heard a byte from the host
  uint64_t last_command_tick = 0;  // ... and a whole command (a reliable frame: what feeds its heartbeat)
  gp_decoder host_frames{};
  uint64_t last_step_tick = 0;  // virtual time either motor last took a step
  // The firmware's FAULT events as they leave the MCU (before any injected damage): when the
  // alarm was raised, in virtual time, for measuring reaction times.
  gp_decoder mcu_frames{};
  uint64_t fault_event_tick = 0;
  int fault_event_seq = -1;
  std::atomic<uint64_t> now_ticks{0};
  std::unique_ptr<FlashedChip> chip;  // with options.flash_path: the ROM bootloader and flash
  bool halted = false;                // GO found nothing bootable: the MCU hangs, silent
  std::string flashed_version, flashed_build;

  // emulator.cpp
  bool firmware_running() const { return !halted && !(chip && chip->in_bootloader()); }
  bool link_down() const { return faults.link_down(real_seconds()); }
  void boot_from_flash(rig_reset_cause cause);
  void reset(rig_reset_cause cause);
  size_t serial_out(const uint8_t* data, size_t len);
  void feed_firmware(const uint8_t* data, size_t len);
  void on_trigger(const sim_trigger_info& info);
  void service_io();
  void advance(uint64_t ticks);
  void loop();
  void close();  // every endpoint and file; the process may make another Emulator

  // emulator_control.cpp
  std::string execute(const std::string& line);
  std::string status_json() const;
  void run_commands();
  void run_scheduled(const std::string& line);
};

}  // namespace goniocal::sim
