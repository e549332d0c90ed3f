// The emulator's command line (see emulator_cli.h), shared by goniocal-emulator, `goniocal
// emulator` and goniocal-rig-emulator. `goniocal-emulator --help` documents it; so does
// firmware/port/sim/README.md.
#include "emulator_cli.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "plant_config.h"

namespace goniocal::sim {
namespace {

// One option: its flag, the names of its values (0, 1 or 2 of them) and what it sets.
struct Spec {
  std::string flag;
  std::vector<std::string> values;
  std::string help;
  std::function<void(const std::vector<std::string>&)> set;
};

std::vector<Spec> specs(const EmulatorFront& front, EmulatorCommandLine& line) {
  EmulatorOptions& o = line.options;
  std::vector<Spec> all = {
      {"--plant", {"FILE"}, "the simulated table: each axis' dynamics, gear and encoder errors, index, limits, and the "
                            "camera's exposure timing (JSON, firmware/port/sim/README.md)",
       [&line](const auto& v) { line.plant_path = v[0]; }},
      {"--no-pty", {}, "no pseudo-terminal (then give --tcp)", [&o](const auto&) { o.open_pty = false; }},
      {"--tcp", {"PORT"}, "also serve the serial line on 127.0.0.1:PORT, one client at a time (0: any free port)",
       [&o](const auto& v) {
         const double port = parse_number("--tcp", v[0]);
         if (!(port >= 0 && port <= 65535 && port == std::floor(port)))
           throw std::invalid_argument("--tcp needs a port 0..65535, got '" + v[0] + "'");
         o.tcp_port = static_cast<int>(port);
       }},
      {"--control", {"SOCKET"}, "take control commands on this Unix socket, one per line, one reply line each",
       [&o](const auto& v) { o.control_path = v[0]; }},
      {"--ground-truth", {"FILE"}, "write one CSV row per trigger pulse: the true angles and counts (README.md)",
       [&o](const auto& v) { o.ground_truth_path = v[0]; }},
      {"--speed", {"X|max"}, "virtual seconds per wall second while the firmware moves, homes or triggers "
                             "(default 20; max: unpaced); idle, the virtual clock follows the wall clock",
       [&o](const auto& v) {
         o.speed = v[0] == "max" ? 0.0 : parse_number("--speed", v[0]);
         if (!(o.speed >= 0 && std::isfinite(o.speed)))
           throw std::invalid_argument("--speed must be positive or 'max', got '" + v[0] + "'");
       }},
      {"--reset-cause", {"CAUSE"}, "the cause of the first boot the firmware reports: power-on (default), watchdog, pin",
       [&o](const auto& v) {
         if (v[0] == "watchdog") o.reset_cause = RIG_RESET_WATCHDOG;
         else if (v[0] == "pin") o.reset_cause = RIG_RESET_PIN;
         else if (v[0] == "power-on") o.reset_cause = RIG_RESET_POWER_ON;
         else throw std::invalid_argument("--reset-cause: unknown cause '" + v[0] + "' (power-on, watchdog, pin)");
       }},
      {"--seed", {"N"}, "seed of the injected faults' random numbers (default 1)",
       [&line](const auto& v) {
         const double seed = parse_number("--seed", v[0]);
         if (!(seed >= 0 && seed == std::floor(seed) && seed < 1.8e19))
           throw std::invalid_argument("--seed needs a whole number >= 0, got '" + v[0] + "'");
         line.options.seed = static_cast<uint64_t>(seed);
         line.seed_given = true;
       }},
      {"--inject", {"CMD"}, "a control command run at start (repeatable)", [&line](const auto& v) { line.inject.push_back(v[0]); }},
      {"--inject-at", {"SECONDS", "CMD"}, "a control command at this virtual (firmware) time, which runs --speed "
                                          "times faster than the wall clock while the firmware is busy (repeatable)",
       [&line](const auto& v) { line.inject_at.emplace_back(parse_number("--inject-at", v[0]), v[1]); }},
      {"--inject-after", {"SECONDS", "CMD"}, "a control command this many wall-clock seconds after start (repeatable)",
       [&line](const auto& v) { line.inject_after.emplace_back(parse_number("--inject-after", v[0]), v[1]); }},
      {"--flash", {"FILE"}, "the MCU's flash as a file (1 MiB + option bytes; absent: a chip holding the built-in firmware): "
                            "ENTER_BOOTLOADER "
                            "then jumps to the modelled STM32 ROM bootloader (AN3155) on the same line, and GO boots "
                            "what was flashed (IDENTIFY reports its version record)",
       [&o](const auto& v) { o.flash_path = v[0]; }},
      {"--boot-rom", {}, "with --flash: start in the ROM bootloader (BOOT0 held high)",
       [&o](const auto&) { o.start_in_bootloader = true; }},
  };
  for (const EmulatorFront::Option& extra : front.options) {
    std::vector<std::string> values;
    if (!extra.value.empty()) values.push_back(extra.value);
    auto set = extra.set;
    all.push_back({extra.flag, values, extra.help, [set](const auto& v) { set(v.empty() ? std::string() : v[0]); }});
  }
  return all;
}

std::string synopsis(const std::vector<Spec>& all) {
  std::string text;
  for (const Spec& s : all) {
    std::string one = "[" + s.flag;
    for (const std::string& v : s.values) one += " " + v;
    one += "]";
    text += " " + one;
  }
  return text;
}

[[noreturn]] void usage_error(const EmulatorFront& front, const std::string& why) {
  EmulatorCommandLine scratch;
  const std::vector<Spec> all = specs(front, scratch);
  std::fprintf(stderr, "%s: %s\nusage: %s%s\n(%s --help says what each option does)\n", front.program.c_str(),
               why.c_str(), front.program.c_str(), synopsis(all).c_str(), front.program.c_str());
  std::exit(2);
}

// "  FLAG VALUE   help text", the help wrapped at 100 columns under itself.
void print_wrapped(const std::string& left, const std::string& help) {
  constexpr size_t kIndent = 30, kWidth = 100;
  std::string line = "  " + left;
  line.resize(std::max(line.size() + 1, kIndent), ' ');
  size_t start = 0;
  while (start < help.size()) {
    size_t end = help.size();
    if (line.size() + (end - start) > kWidth) {
      end = help.rfind(' ', start + (kWidth - line.size()));
      if (end == std::string::npos || end <= start) end = help.find(' ', start);
      if (end == std::string::npos) end = help.size();
    }
    std::printf("%s%s\n", line.c_str(), help.substr(start, end - start).c_str());
    start = end < help.size() ? end + 1 : end;
    line.assign(kIndent, ' ');
  }
}

[[noreturn]] void help(const EmulatorFront& front) {
  EmulatorCommandLine scratch;
  const std::vector<Spec> all = specs(front, scratch);
  std::printf("%s: %s\n\nusage: %s [OPTION]...\n\noptions:\n", front.program.c_str(), front.summary.c_str(),
              front.program.c_str());
  for (const Spec& s : all) {
    std::string left = s.flag;
    for (const std::string& v : s.values) left += " " + v;
    print_wrapped(left, s.help);
  }
  print_wrapped("-h, --help", "this text");
  std::printf(
      "\nIt prints, one per line: \"pty /dev/pts/N\" (without --no-pty), \"tcp 127.0.0.1:PORT\" (with --tcp), "
      "\"control SOCKET\" (with --control)%s, then \"ready\".\n"
      "\nControl commands (--inject*, or lines on the control socket; each answered \"ok ...\" or \"error ...\"):\n"
      "  estop on|off; driver-fault AXIS on|off; stall AXIS on|off; encoder-dropout AXIS on|off;\n"
      "  exposure never|normal; link-drop P, link-corrupt P (per byte, both directions); link-duplicate P\n"
      "  (per frame); disconnect MS (wall clock; 0 plugs the cable back); disconnect-every SECONDS MS\n"
      "  (0 = off); reset [power-on|watchdog|pin|bootloader]; status (JSON: true angles, motor steps,\n"
      "  trigger pulses, link state, injection counts); quit. AXIS is psi, phi, 0 or 1.\n",
      front.prints.empty() ? "" : (", " + front.prints).c_str());
  if (!front.commands.empty()) std::printf("  %s\n", front.commands.c_str());
  std::printf("\nexamples:\n");
  for (const std::string& example : front.examples) std::printf("  %s\n", example.c_str());
  std::exit(0);
}

Emulator* g_emulator = nullptr;

void on_signal(int) {
  if (g_emulator != nullptr) g_emulator->stop();
}

}  // namespace

double parse_number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') throw std::invalid_argument(flag + " needs a number, got '" + text + "'");
  return v;
}

EmulatorCommandLine parse_emulator_command_line(const EmulatorFront& front, int argc, char** argv) {
  EmulatorCommandLine line;
  const std::vector<Spec> all = specs(front, line);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") help(front);
    const Spec* spec = nullptr;
    for (const Spec& s : all) {
      if (s.flag == arg) spec = &s;
    }
    if (spec == nullptr) usage_error(front, "unknown argument '" + arg + "'");
    if (i + static_cast<int>(spec->values.size()) >= argc) usage_error(front, arg + " needs a value");
    const std::vector<std::string> values(argv + i + 1, argv + i + 1 + spec->values.size());
    i += static_cast<int>(spec->values.size());
    try {
      spec->set(values);
    } catch (const std::invalid_argument& e) {
      usage_error(front, e.what());
    }
  }
  if (!line.options.open_pty && line.options.tcp_port < 0) usage_error(front, "nothing to talk to: give a pty or --tcp");
  if (line.options.start_in_bootloader && line.options.flash_path.empty()) usage_error(front, "--boot-rom needs --flash FILE");
  return line;
}

void apply_injections(const EmulatorFront& front, const EmulatorCommandLine& line, Emulator& emulator) {
  for (const std::string& cmd : line.inject) {
    const std::string reply = emulator.command(cmd);
    if (reply.rfind("ok", 0) != 0) usage_error(front, "--inject '" + cmd + "': " + reply);
  }
  for (const auto& [at, cmd] : line.inject_at) emulator.command_at(at, cmd);
  for (const auto& [at, cmd] : line.inject_after) emulator.command_after(at, cmd);
}

void print_endpoints(const Emulator& emulator, const EmulatorOptions& options) {
  if (!emulator.pty_path().empty()) std::printf("pty %s\n", emulator.pty_path().c_str());
  if (emulator.tcp_port() >= 0) std::printf("tcp 127.0.0.1:%d\n", emulator.tcp_port());
  if (!options.control_path.empty()) std::printf("control %s\n", options.control_path.c_str());
}

void run_until_signal(Emulator& emulator) {
  std::printf("ready\n");
  std::fflush(stdout);
  g_emulator = &emulator;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  emulator.run();
  g_emulator = nullptr;
}

int emulator_main(int argc, char** argv) {
  EmulatorFront front;
  front.examples = {
      "goniocal-emulator --speed max --control /tmp/emu.sock --ground-truth truth.csv",
      "goniocal-emulator --no-pty --tcp 5000 --plant plant.json --inject 'link-corrupt 0.001' --inject-at 40 'estop on'",
      "goniocal-emulator --flash chip.bin --reset-cause watchdog   # then: goniocal flash firmware.elf --port PTY"};
  EmulatorCommandLine line = parse_emulator_command_line(front, argc, argv);
  try {
    if (!line.plant_path.empty()) load_plant_config(line.plant_path, line.options);
    Emulator emulator(line.options);
    apply_injections(front, line, emulator);
    print_endpoints(emulator, line.options);
    run_until_signal(emulator);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal-emulator: error: %s\n", e.what());
    return 3;
  }
  return 0;
}

}  // namespace goniocal::sim
