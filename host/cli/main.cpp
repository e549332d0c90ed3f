// The `goniocal` command line: a thin front end over the host library.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string_view>

#include "cli/commands.h"
#include "cli/style.h"
#include "io/provenance.h"

int main(int argc, char** argv) {
  CLI::App app{"goniocal: metrology-grade camera calibration on a two-axis rotary table"};
  goniocal::cli::configure_app(app);
  app.require_subcommand(1);
  goniocal::io::record_command_line(argc, argv);
  // `goniocal --version --json`: CLI11 answers --version before it sees other flags.
  if (argc == 3 && ((std::string_view(argv[1]) == "--version" && std::string_view(argv[2]) == "--json") ||
                    (std::string_view(argv[1]) == "--json" && std::string_view(argv[2]) == "--version"))) {
    std::fputs(goniocal::cli::version_text(true).c_str(), stdout);
    return 0;
  }
  int exit_code = 0;
  goniocal::cli::add_version_command(app, exit_code);
  goniocal::cli::add_rig_commands(app, exit_code);
  goniocal::cli::add_rig_control_commands(app, exit_code);
  goniocal::cli::add_chessboard_commands(app, exit_code);
  goniocal::cli::add_solve_commands(app, exit_code);
  goniocal::cli::add_camera_commands(app, exit_code);
  goniocal::cli::add_flash_commands(app, exit_code);
  goniocal::cli::add_run_commands(app, exit_code);
  goniocal::cli::add_web_commands(app, exit_code);
  goniocal::cli::add_completion_command(app, exit_code);
  goniocal::cli::finish_app(app);
  return goniocal::cli::run_app(app, argc, argv, exit_code);
}
