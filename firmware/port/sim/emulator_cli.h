// The emulator's command line, the one front of goniocal-emulator, `goniocal emulator` and
// goniocal-rig-emulator: one option parser (a program adds its own options, the rig emulator its
// camera and scene), the injections given on it, the endpoint lines it prints, and the run until
// SIGINT/SIGTERM or "quit".
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "emulator.h"

namespace goniocal::sim {

// What a program adds to the emulator's command line and prints.
struct EmulatorFront {
  struct Option {
    std::string flag;   // "--scene"
    std::string value;  // "FILE"; "" for a switch
    std::string help;
    // Takes the value ("" for a switch); throws std::invalid_argument saying what is wrong.
    std::function<void(const std::string& value)> set;
  };
  std::string program = "goniocal-emulator";
  std::string summary = "the rig firmware on a simulated two-axis table";
  std::vector<Option> options;
  std::string commands;  // the control commands it adds, for --help
  std::string prints;    // the lines it prints before "ready", for --help
  std::vector<std::string> examples;
};

// The emulator's own options as given.
struct EmulatorCommandLine {
  EmulatorOptions options;
  std::string plant_path;  // "" = the default plant; read it with load_plant_config
  bool seed_given = false;
  std::vector<std::string> inject;
  std::vector<std::pair<double, std::string>> inject_at, inject_after;  // virtual / wall seconds
};

// Parses argv (argv[0] skipped). --help prints every option and exits 0; a bad argument prints
// what is wrong and the usage on stderr and exits 2.
EmulatorCommandLine parse_emulator_command_line(const EmulatorFront& front, int argc, char** argv);

// A number for `flag`; throws std::invalid_argument naming the flag.
double parse_number(const std::string& flag, const std::string& text);

// Runs --inject (a refused one prints why and exits 2) and schedules --inject-at/--inject-after.
void apply_injections(const EmulatorFront& front, const EmulatorCommandLine& line, Emulator& emulator);

// Prints "pty PATH", "tcp 127.0.0.1:PORT" and "control SOCKET" as configured.
void print_endpoints(const Emulator& emulator, const EmulatorOptions& options);

// Prints "ready" and runs the emulator until SIGINT, SIGTERM or "quit".
void run_until_signal(Emulator& emulator);

// goniocal-emulator (and `goniocal emulator`): returns the exit code: 0; 2 for bad arguments
// (exits from the parser); 3 for a bad plant file or an endpoint that cannot be opened.
int emulator_main(int argc, char** argv);

}  // namespace goniocal::sim
