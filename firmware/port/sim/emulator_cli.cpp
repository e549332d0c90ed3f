// The emulator's command line, shared by `goniocal-emulator` and `goniocal emulator`:
//
//   goniocal-emulator [--plant FILE] [--no-pty] [--tcp PORT] [--control SOCKET]
//                     [--ground-truth FILE] [--speed X|max] [--reset-cause watchdog]
//                     [--seed N] [--inject CMD]... [--inject-at SECONDS CMD]...
//                     [--inject-after SECONDS CMD]... [--flash FILE [--boot-rom]]
// --inject-at is virtual (firmware) time, which runs --speed times faster than the wall clock
// while the firmware is busy; --inject-after is wall-clock time since start. Both log to stderr
// when they fire, with both clocks.
// --flash gives the MCU a flash (a file): ENTER_BOOTLOADER then jumps to the modelled STM32 ROM
// bootloader on the same port, and GO boots what was flashed (IDENTIFY reports its record).
//
// Prints one line per endpoint on stdout, then "ready":
//   pty /dev/pts/N
//   tcp 127.0.0.1:PORT
//   control /path/to/socket
//   ready
// Injection commands (--inject, --inject-at, or lines on the control socket, each answered
// "ok ..." or "error ..."): estop on|off; driver-fault AXIS on|off; stall AXIS on|off;
// encoder-dropout AXIS on|off; exposure never|normal; link-drop P; link-corrupt P (per byte);
// link-duplicate P (per frame: the whole frame sent again); disconnect MS (wall-clock ms);
// disconnect-every SECONDS MS (wall clock; 0 = off); reset [power-on|watchdog|pin|bootloader];
// status; quit. AXIS is psi|phi|0|1. `status` answers JSON with the plant's state and
// "injected": the count of every fault injected so far, by kind (bytes_corrupted,
// bytes_dropped, frames_duplicated, disconnects, estop, driver-fault, stall, encoder-dropout,
// exposure-never, reset).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "emulator.h"

namespace goniocal::sim {
namespace {

Emulator* g_emulator = nullptr;

void on_signal(int) {
  if (g_emulator != nullptr) g_emulator->stop();
}

[[noreturn]] void usage(const std::string& why, int exit_code = 2) {
  std::fprintf(exit_code == 0 ? stdout : stderr,
               "goniocal-emulator: %s\n"
               "usage: goniocal-emulator [--plant FILE] [--no-pty] [--tcp PORT] [--control SOCKET]\n"
               "         [--ground-truth FILE] [--speed X|max] [--reset-cause watchdog|pin|power-on]\n"
               "         [--seed N] [--inject CMD]... [--inject-at VIRTUAL_SECONDS CMD]...\n"
               "         [--inject-after WALL_SECONDS CMD]... [--flash FILE [--boot-rom]]\n",
               why.c_str());
  std::exit(exit_code);
}

double parse_number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (*text == '\0' || *end != '\0') usage(flag + " needs a number, got '" + text + "'");
  return v;
}

}  // namespace

int emulator_main(int argc, char** argv) {
  EmulatorOptions options;
  std::vector<std::string> injections;
  std::vector<std::pair<double, std::string>> timed, timed_real;
  std::string plant;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](int n = 1) -> const char* {
      if (i + n >= argc) usage(arg + " needs a value");
      i += 1;
      return argv[i];
    };
    if (arg == "--plant") plant = value();
    else if (arg == "--no-pty") options.open_pty = false;
    else if (arg == "--tcp") options.tcp_port = static_cast<int>(parse_number(arg, value()));
    else if (arg == "--control") options.control_path = value();
    else if (arg == "--ground-truth") options.ground_truth_path = value();
    else if (arg == "--flash") options.flash_path = value();
    else if (arg == "--boot-rom") options.start_in_bootloader = true;
    else if (arg == "--speed") {
      const std::string v = value();
      options.speed = v == "max" ? 0.0 : parse_number(arg, v.c_str());
      if (options.speed < 0) usage("--speed must be positive or 'max'");
    } else if (arg == "--reset-cause") {
      const std::string v = value();
      if (v == "watchdog") options.reset_cause = RIG_RESET_WATCHDOG;
      else if (v == "pin") options.reset_cause = RIG_RESET_PIN;
      else if (v == "power-on") options.reset_cause = RIG_RESET_POWER_ON;
      else usage("--reset-cause: unknown cause '" + v + "'");
    } else if (arg == "--seed") options.seed = static_cast<uint64_t>(parse_number(arg, value()));
    else if (arg == "--inject") injections.emplace_back(value());
    else if (arg == "--inject-at") {
      const double at = parse_number(arg, value());
      timed.emplace_back(at, value());
    } else if (arg == "--inject-after") {
      const double at = parse_number(arg, value());
      timed_real.emplace_back(at, value());
    } else if (arg == "--help" || arg == "-h") {
      usage("the rig firmware on a simulated two-axis table", 0);
    } else {
      usage("unknown argument '" + arg + "'");
    }
  }
  if (!options.open_pty && options.tcp_port < 0) usage("nothing to talk to: give a pty or --tcp");
  try {
    if (!plant.empty()) load_plant_config(plant, options);
    Emulator emulator(options);
    for (const std::string& cmd : injections) {
      const std::string reply = emulator.command(cmd);
      if (reply.rfind("ok", 0) != 0) usage("--inject '" + cmd + "': " + reply);
    }
    for (const auto& [at, cmd] : timed) emulator.command_at(at, cmd);
    for (const auto& [at, cmd] : timed_real) emulator.command_after(at, cmd);
    if (!emulator.pty_path().empty()) std::printf("pty %s\n", emulator.pty_path().c_str());
    if (emulator.tcp_port() >= 0) std::printf("tcp 127.0.0.1:%d\n", emulator.tcp_port());
    if (!options.control_path.empty()) std::printf("control %s\n", options.control_path.c_str());
    std::printf("ready\n");
    std::fflush(stdout);
    g_emulator = &emulator;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGPIPE, SIG_IGN);
    emulator.run();
    g_emulator = nullptr;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal-emulator: error: %s\n", e.what());
    return 3;
  }
  return 0;
}

}  // namespace goniocal::sim
