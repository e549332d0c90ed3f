// The emulator: the whole rig firmware (core + protocol endpoint) on Linux, against the
// simulated board, with its serial port on a pty and/or TCP, a paced virtual clock, a
// ground-truth log of every trigger, and fault injection.
//
// One Emulator per process (the firmware is a singleton, as on the MCU). run() is the main
// loop; call it in a thread of its own to embed the emulator (the unattended run attaches a
// virtual camera with add_trigger_hook and runs it in-process).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

extern "C" {
#include "board.h"
}

namespace goniocal::sim {

struct EmulatorOptions {
  sim_axis_params axes[RIG_AXIS_COUNT];
  uint32_t exposure_delay_us = 30;
  uint32_t exposure_us = 2000;
  bool open_pty = true;
  int tcp_port = -1;                 // -1: none; 0: any free port
  std::string control_path;          // Unix socket for fault injection ("" = none)
  std::string ground_truth_path;     // CSV of the true angles at every trigger ("" = none)
  // Virtual seconds per real second while the firmware is busy (moving, homing, triggering);
  // 0 = as fast as the CPU allows. Idle, the virtual clock follows real time.
  double speed = 20.0;
  rig_reset_cause reset_cause = RIG_RESET_POWER_ON;
  uint64_t seed = 1;                 // for the link fault injection's random numbers
  // The MCU's flash as a file (1 MiB + option bytes). With it, ENTER_BOOTLOADER jumps to the
  // modelled ROM bootloader (AN3155 on the same serial port), and GO boots what was flashed:
  // IDENTIFY then reports that image's version record. "" = no bootloader.
  std::string flash_path;
  bool start_in_bootloader = false;  // BOOT0 held high at power-up
  EmulatorOptions();
};

// What a trigger hook sees (see sim_trigger_info in board.h), plus the angles relative to
// each axis' index, which is what a homed firmware reports.
struct TriggerEvent {
  sim_trigger_info info;
  double from_index_deg[RIG_AXIS_COUNT];
};
using TriggerHook = std::function<void(const TriggerEvent&)>;

// A control command a program adds to the emulator's own (the rig emulator's camera and LED):
// given the whole line, its reply ("ok ..." or "error ..."), or nullopt when the line is not one
// of its commands.
using CommandHandler = std::function<std::optional<std::string>(const std::string& line)>;

class Emulator {
 public:
  explicit Emulator(const EmulatorOptions& options);
  ~Emulator();
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  const std::string& pty_path() const;  // "" without a pty
  int tcp_port() const;                 // the bound port, -1 without TCP
  // Registers a callback run (in the emulator's thread) at every rising edge of the trigger
  // output. Call before run().
  void add_trigger_hook(TriggerHook hook);
  // Adds commands to the control language, tried before the emulator's own, in the emulator's
  // thread; `usage` names them for the error that lists every command. Call before run().
  void add_commands(const std::string& usage, CommandHandler handler);
  // Executes one fault-injection / query command (the control socket's language); returns
  // "ok ..." or "error ...". Thread-safe: from another thread while running, the run loop
  // executes it at its next turn and this waits for the reply.
  std::string command(const std::string& line);
  // Schedules a command at a virtual time (the firmware's clock, seconds since start). The
  // virtual clock follows the wall clock while the firmware idles and runs `speed` times faster
  // while it is busy, so "at 40 s" of virtual time can come a few wall seconds into a run.
  void command_at(double virtual_seconds, const std::string& line);
  // Schedules a command at a wall-clock time (seconds since the emulator was created).
  void command_after(double real_seconds, const std::string& line);
  // Runs until stop() (or a "quit" command).
  void run();
  void stop();
  uint64_t virtual_ticks() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace goniocal::sim
