// Each front-end area adds its subcommands to the one `goniocal` app. A command's callback
// stores its exit code in `exit_code`; errors are thrown as goniocal::Error and mapped to
// exit codes in main.cpp. Keep CLI11 out of every other header: it is slow to compile.
#pragma once

namespace CLI {
class App;
}

#include <string>

namespace goniocal::cli {

// `goniocal --version` (and `version --json`): version, git commit, build date, library versions.
std::string version_text(bool json);

// Registration functions, one per area; each lives in host/cli/<area>_commands.cpp.
// Add yours here and call it from main.cpp.
void add_version_command(CLI::App& app, int& exit_code);  // version, --version
void add_rig_commands(CLI::App& app, int& exit_code);  // ports, rig (group) + rig info; before other rig users
void add_rig_control_commands(CLI::App& app, int& exit_code);  // rig status/home/move/trigger/config/..., emulator
void add_chessboard_commands(CLI::App& app, int& exit_code);  // pattern, chessboard detect/calibrate
void add_solve_commands(CLI::App& app, int& exit_code);  // solve, simulate, report, compare
void add_camera_commands(CLI::App& app, int& exit_code);  // cameras, spot
void add_flash_commands(CLI::App& app, int& exit_code);   // flash
void add_run_commands(CLI::App& app, int& exit_code);     // run
void add_web_commands(CLI::App& app, int& exit_code);     // live, serve (host/web)
void add_completion_command(CLI::App& app, int& exit_code);  // completion (after every other command)

}  // namespace goniocal::cli
